#pragma once
/// Which frame first reflects which goal.move: the load tester's latency association for one
/// scene, kept conservative so that it can over-report a round trip but never under-report one.
///
/// What the server guarantees (server/scene/scene_service.cpp): goal.move notifications of a
/// scene are applied in arrival order, several that arrive while a solve is pending are coalesced
/// into one solve, and every solve increments the scene's `rev` by exactly one and publishes a
/// frame carrying that rev. So, when the only editors of the scene are the E dragging connections
/// of this process ("editors"), each sending moves 1, 2, 3, ... over its own connection (TCP keeps
/// them in order), rev r of the scene includes a prefix 1..m_c(r) of every editor c's moves, and
///
///   sum over c of (m_c(r) - m_c(A)) >= r - R_A          for any earlier known state A at rev R_A
///
/// (each rev after R_A took at least one move). Editor c's own share is therefore at least
///
///   L_c(r) = m_c(A) + max(0, (r - R_A) - sum over d != c of (S_d(T) - m_d(A)))
///
/// where S_d(T) counts the moves editor d had sent when the frame was received at T (moves not yet
/// sent cannot be in it). Move k of editor c is matched to the first frame received by c with
/// L_c(r) >= k, which provably contains it; its round trip is that frame's receipt time minus the
/// move's intended send time. Without coalescing (and with one editor) the bound is exact. With
/// coalescing it lags until an anchor restores it: an anchor is the scene's exact state (R, m_c(R)
/// for every editor), read by the client with constraint.list (the goal target of each editor names
/// its last applied move, see drag_path.hpp). The tracker asks for one when a move sent before a
/// frame arrived is still unmatched after it (wants_anchor()).
///
/// Times are integers (ns on any one clock). Plain data and logic; not thread-safe (the load
/// tester runs a scene's connections on one strand).

#include <cstdint>
#include <deque>
#include <vector>

namespace stance::load {

/// A move matched to the first frame that provably reflects it.
struct MoveMatch {
  int editor = 0;
  std::uint64_t move = 0;       ///< 1-based index of the editor's move
  std::int64_t intended = 0;    ///< when the move was meant to be sent, ns
  std::int64_t received = 0;    ///< when the matching frame arrived, ns
  std::uint64_t frame_rev = 0;  ///< that frame's rev
  std::int64_t round_trip() const { return received - intended; }
};

class MoveTracker {
 public:
  /// `editors` >= 1 connections drag this scene; the scene is at `rev0` with none of their moves
  /// applied (after all of them added their constraints).
  MoveTracker(int editors, std::uint64_t rev0);

  /// Editor `editor` sent its next move (returned, 1-based) at `sent`, meant for `intended`.
  std::uint64_t on_sent(int editor, std::int64_t intended, std::int64_t sent);

  /// Editor `editor` received a frame of the scene with `rev` at `received`; appends the moves
  /// this frame (or an earlier one, re-examined) now provably reflects to `out`, in order.
  void on_frame(int editor, std::uint64_t rev, std::int64_t received, std::vector<MoveMatch>& out);

  /// The scene's exact state: at `rev` it had applied moves 1..applied[c] of each editor c
  /// (applied.size() == editors). Appends the moves it resolves to `out`. An anchor that
  /// contradicts what was sent (more moves applied than sent) is counted in violations() and
  /// ignored.
  void on_anchor(std::uint64_t rev, const std::vector<std::uint64_t>& applied,
                 std::vector<MoveMatch>& out);

  /// True when some editor has a move it sent before its latest frame arrived that is still
  /// unmatched: either the move is in flight or the bound lags behind a coalesced solve, and an
  /// anchor would tell.
  bool wants_anchor() const;

  int editors() const { return static_cast<int>(editors_.size()); }
  std::uint64_t sent(int editor) const { return editors_[editor].sent; }
  std::uint64_t matched(int editor) const { return editors_[editor].matched; }
  std::uint64_t unmatched() const;  ///< moves sent and not (yet) matched, all editors
  /// Frames whose bound exceeded the moves sent, or anchors contradicting them: the scene had an
  /// editor outside this tracker (another client), so matches may be wrong. 0 in a valid run.
  std::uint64_t violations() const { return violations_; }
  /// The newest anchor's rev and its moves applied in total, and the rev the tracker started at:
  /// (moves applied) - (anchor rev - start rev) is the number of moves coalesced into another's
  /// solve up to that anchor.
  std::uint64_t anchor_rev() const { return anchors_.back().rev; }
  std::uint64_t anchor_applied() const { return anchors_.back().total; }
  std::uint64_t start_rev() const { return anchors_.front().rev; }

 private:
  struct Move {
    std::uint64_t index = 0;
    std::int64_t intended = 0;
    std::int64_t sent = 0;
  };
  struct Frame {
    std::uint64_t rev = 0;
    std::int64_t received = 0;
    std::uint64_t own_sent = 0;     ///< S_c(T)
    std::uint64_t others_sent = 0;  ///< sum over d != c of S_d(T)
  };
  struct Editor {
    std::uint64_t sent = 0;
    std::uint64_t matched = 0;
    std::deque<Move> pending;  ///< sent, unmatched, in order
    std::deque<Frame> frames;  ///< received since the oldest pending move was sent
    std::int64_t last_frame = INT64_MIN;
  };
  struct Anchor {
    std::uint64_t rev = 0;
    std::vector<std::uint64_t> applied;  ///< m_c(rev) per editor
    std::uint64_t total = 0;             ///< their sum
  };

  std::uint64_t bound(int editor, const Frame& f);
  void match(int editor, std::vector<MoveMatch>& out);

  std::vector<Editor> editors_;
  std::vector<Anchor> anchors_;  ///< by rev ascending; the first is the start
  std::uint64_t violations_ = 0;
};

}  // namespace stance::load
