#include "move_tracker.hpp"

#include <algorithm>
#include <stdexcept>

namespace stance::load {

namespace {
constexpr std::size_t kMaxAnchors = 32;  // the start and the newest ones
}

MoveTracker::MoveTracker(int editors, std::uint64_t rev0) {
  if (editors < 1) throw std::invalid_argument("MoveTracker: editors must be >= 1");
  editors_.resize(static_cast<std::size_t>(editors));
  anchors_.push_back(Anchor{rev0, std::vector<std::uint64_t>(editors_.size(), 0), 0});
}

std::uint64_t MoveTracker::on_sent(int editor, std::int64_t intended, std::int64_t sent) {
  Editor& e = editors_.at(static_cast<std::size_t>(editor));
  e.pending.push_back(Move{++e.sent, intended, sent});
  return e.sent;
}

void MoveTracker::on_frame(int editor, std::uint64_t rev, std::int64_t received,
                           std::vector<MoveMatch>& out) {
  Editor& e = editors_.at(static_cast<std::size_t>(editor));
  e.last_frame = std::max(e.last_frame, received);
  if (e.pending.empty()) return;  // it can only reflect moves already matched
  std::uint64_t all_sent = 0;
  for (const Editor& d : editors_) all_sent += d.sent;
  e.frames.push_back(Frame{rev, received, e.sent, all_sent - e.sent});
  match(editor, out);
}

void MoveTracker::on_anchor(std::uint64_t rev, const std::vector<std::uint64_t>& applied,
                            std::vector<MoveMatch>& out) {
  if (applied.size() != editors_.size()) {
    throw std::invalid_argument("MoveTracker::on_anchor: one count per editor expected");
  }
  // An anchor cannot say more moves were applied than were sent, nor fewer than an older anchor
  // of a lower or equal rev already showed (each editor's moves apply in order).
  Anchor a{rev, applied, 0};
  for (std::size_t c = 0; c < editors_.size(); ++c) {
    if (applied[c] > editors_[c].sent) {
      ++violations_;
      return;
    }
    a.total += applied[c];
  }
  for (const Anchor& old : anchors_) {
    for (std::size_t c = 0; c < editors_.size(); ++c) {
      const bool behind = old.rev <= rev && applied[c] < old.applied[c];
      const bool ahead = old.rev >= rev && applied[c] > old.applied[c];
      if (behind || ahead) {
        ++violations_;
        return;
      }
    }
  }
  const auto at = std::upper_bound(anchors_.begin() + 1, anchors_.end(), rev,
                                   [](std::uint64_t r, const Anchor& x) { return r < x.rev; });
  anchors_.insert(at, std::move(a));
  if (anchors_.size() > kMaxAnchors) anchors_.erase(anchors_.begin() + 1);
  for (int c = 0; c < editors(); ++c) match(c, out);
}

bool MoveTracker::wants_anchor() const {
  return std::any_of(editors_.begin(), editors_.end(), [](const Editor& e) {
    return !e.pending.empty() && e.pending.front().sent <= e.last_frame;
  });
}

std::uint64_t MoveTracker::unmatched() const {
  std::uint64_t n = 0;
  for (const Editor& e : editors_) n += e.pending.size();
  return n;
}

std::uint64_t MoveTracker::bound(int editor, const Frame& f) {
  std::uint64_t best = 0;
  for (const Anchor& a : anchors_) {
    if (a.rev > f.rev) break;
    const std::uint64_t own = a.applied[static_cast<std::size_t>(editor)];
    const std::uint64_t others_applied = a.total - own;
    // Moves of the other editors that may be in revs (R_A, r]: sent by T, not applied at R_A.
    const std::uint64_t others_open =
        f.others_sent > others_applied ? f.others_sent - others_applied : 0;
    const std::uint64_t revs = f.rev - a.rev;
    best = std::max(best, own + (revs > others_open ? revs - others_open : 0));
  }
  if (best > f.own_sent) {  // impossible unless someone else edits the scene
    ++violations_;
    best = f.own_sent;
  }
  return best;
}

void MoveTracker::match(int editor, std::vector<MoveMatch>& out) {
  Editor& e = editors_[static_cast<std::size_t>(editor)];
  // Moves match in order: a frame holding move k holds k - 1 too.
  std::size_t from = 0;
  while (!e.pending.empty()) {
    const Move& m = e.pending.front();
    bool found = false;
    for (std::size_t i = from; i < e.frames.size(); ++i) {
      const Frame& f = e.frames[i];
      if (f.received < m.sent) continue;  // arrived before the move left: cannot hold it
      if (bound(editor, f) >= m.index) {
        out.push_back(MoveMatch{editor, m.index, m.intended, f.received, f.rev});
        from = i;
        found = true;
        break;
      }
    }
    if (!found) break;
    e.pending.pop_front();
    ++e.matched;
  }
  // Frames that arrived before the oldest pending move was sent cannot reflect it.
  while (!e.frames.empty() &&
         (e.pending.empty() || e.frames.front().received < e.pending.front().sent)) {
    e.frames.pop_front();
  }
}

}  // namespace stance::load
