#include "move_tracker.hpp"

#include <deque>
#include <map>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace stance::load {
namespace {

TEST(MoveTracker, RejectsNoEditors) { EXPECT_THROW(MoveTracker(0, 5), std::invalid_argument); }

TEST(MoveTracker, OneEditorWithoutCoalescingIsExact) {
  MoveTracker t(1, 10);
  std::vector<MoveMatch> out;
  t.on_sent(0, 100, 100);
  t.on_frame(0, 10, 120, out);  // an older frame still in flight: not the move's
  EXPECT_TRUE(out.empty());
  EXPECT_TRUE(t.wants_anchor());  // the move was sent before this frame arrived, unmatched
  t.on_frame(0, 11, 150, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].move, 1u);
  EXPECT_EQ(out[0].round_trip(), 50);
  EXPECT_EQ(out[0].frame_rev, 11u);
  EXPECT_FALSE(t.wants_anchor());
  EXPECT_EQ(t.unmatched(), 0u);
}

TEST(MoveTracker, CoalescedMovesWaitForAnAnchorInsteadOfMatchingEarly) {
  // Moves 1 and 2 are solved together into rev 11. Counting revs alone proves only move 1 is in
  // rev 11, so move 2 must not be matched to it until an anchor says so.
  MoveTracker t(1, 10);
  std::vector<MoveMatch> out;
  t.on_sent(0, 100, 100);
  t.on_sent(0, 200, 200);
  t.on_frame(0, 11, 260, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].move, 1u);
  EXPECT_TRUE(t.wants_anchor());
  out.clear();
  t.on_anchor(11, {2}, out);  // scene.get: at rev 11 the goal is move 2's
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].move, 2u);
  EXPECT_EQ(out[0].received, 260);  // matched to the frame that already arrived
  EXPECT_EQ(t.anchor_applied() - (t.anchor_rev() - t.start_rev()), 1u);  // one move coalesced
}

TEST(MoveTracker, WithoutAnAnchorCoalescingOverReportsButNeverUnderReports) {
  MoveTracker t(1, 10);
  std::vector<MoveMatch> out;
  t.on_sent(0, 100, 100);
  t.on_sent(0, 200, 200);
  t.on_frame(0, 11, 260, out);  // holds moves 1 and 2 in truth
  t.on_sent(0, 300, 300);
  t.on_frame(0, 12, 350, out);  // holds move 3; the bound proves only 2
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[1].move, 2u);
  EXPECT_EQ(out[1].received, 350);  // later than the truth (260): over-reported
}

TEST(MoveTracker, ContradictingAnchorsAreViolations) {
  MoveTracker t(1, 10);
  std::vector<MoveMatch> out;
  t.on_sent(0, 100, 100);
  t.on_anchor(11, {2}, out);  // more applied than sent
  EXPECT_EQ(t.violations(), 1u);
  t.on_anchor(11, {1}, out);
  t.on_anchor(12, {0}, out);  // a later rev with fewer moves applied
  EXPECT_EQ(t.violations(), 2u);
  EXPECT_THROW(t.on_anchor(12, {0, 0}, out), std::invalid_argument);
}

TEST(MoveTracker, AFrameAheadOfTheMovesSentIsAViolation) {
  // Revs nobody here caused: another client edits the scene.
  MoveTracker t(1, 10);
  std::vector<MoveMatch> out;
  t.on_sent(0, 100, 100);
  t.on_frame(0, 13, 150, out);
  EXPECT_GE(t.violations(), 1u);
}

// A simulated server: moves of E editors reach a queue in send order; at random ticks the server
// takes every queued move (one solve, rev + 1, coalescing what waited) and sends a frame to each
// editor after a random delay (frames to one editor stay in order; some are replaced by a newer
// one before being sent, as the server's latest-only frame queue does). The truth is the first
// frame each editor receives whose rev includes the move; the tracker must never match a move to
// an earlier frame (no under-reporting), and, with anchors, must match every move eventually.
struct Simulation {
  int editors = 1;
  double send_p = 0.3, solve_p = 0.5, drop_p = 0.0, anchor_p = 0.0;
  bool probe_when_wanted = false;  ///< as stance-load does: read the state 1 tick after asking
  int max_delay = 3;
  std::uint64_t seed = 1;

  struct Result {
    std::uint64_t moves = 0, matched = 0, exact = 0, early = 0, violations = 0;
  };

  Result run(int ticks) const {
    std::mt19937_64 rng(seed);
    std::bernoulli_distribution send(send_p), solve(solve_p), drop(drop_p), anchor(anchor_p);
    std::uniform_int_distribution<int> delay(1, max_delay);
    const std::uint64_t rev0 = 40;
    MoveTracker tracker(editors, rev0);
    std::uint64_t rev = rev0;
    std::deque<std::pair<int, std::uint64_t>> queue;  // (editor, move)
    std::vector<std::uint64_t> applied(editors, 0), sent(editors, 0);
    std::vector<std::vector<std::uint64_t>> solved_at(editors, {0});  // move -> rev holding it
    // Frames in flight per editor: (arrival tick, rev), arrival non-decreasing.
    std::vector<std::deque<std::pair<int, std::uint64_t>>> inflight(editors);
    // Received frames per editor: (tick, rev), to find the truth.
    std::vector<std::vector<std::pair<int, std::uint64_t>>> received(editors);
    std::vector<MoveMatch> out;
    int probe_at = -1;
    Result r;
    const auto check = [&](const std::vector<MoveMatch>& matches) {
      for (const MoveMatch& m : matches) {
        ++r.matched;
        const std::uint64_t holding = solved_at[m.editor][m.move];
        ASSERT_NE(holding, 0u) << "matched a move the server has not solved";
        // The first received frame with rev >= holding.
        std::int64_t truth = -1;
        for (auto [tick, frame_rev] : received[m.editor]) {
          if (frame_rev >= holding) {
            truth = tick;
            break;
          }
        }
        ASSERT_GE(truth, 0);
        EXPECT_GE(m.frame_rev, holding);
        if (m.received < truth) ++r.early;
        if (m.received == truth) ++r.exact;
      }
    };
    for (int tick = 1; tick <= ticks + 4 * max_delay; ++tick) {
      const bool sending = tick <= ticks;
      // Frames arrive.
      for (int e = 0; e < editors; ++e) {
        while (!inflight[e].empty() && inflight[e].front().first <= tick) {
          const auto [at, frame_rev] = inflight[e].front();
          inflight[e].pop_front();
          received[e].push_back({tick, frame_rev});
          out.clear();
          tracker.on_frame(e, frame_rev, tick, out);
          check(out);
        }
      }
      // Moves are sent (in a random editor order).
      if (sending) {
        std::vector<int> order(editors);
        for (int e = 0; e < editors; ++e) order[e] = e;
        std::shuffle(order.begin(), order.end(), rng);
        for (int e : order) {
          if (!send(rng)) continue;
          const std::uint64_t k = tracker.on_sent(e, tick, tick);
          EXPECT_EQ(k, ++sent[e]);
          solved_at[e].push_back(0);
          queue.push_back({e, k});
          ++r.moves;
        }
      }
      // The server solves what waits.
      if (!queue.empty() && (solve(rng) || !sending)) {
        ++rev;
        for (auto [e, k] : queue) {
          solved_at[e][k] = rev;
          applied[e] = k;
        }
        queue.clear();
        for (int e = 0; e < editors; ++e) {
          const int at =
              std::max(tick + delay(rng), inflight[e].empty() ? 0 : inflight[e].back().first);
          // Latest-only: an unsent older frame may be replaced by this one.
          if (!inflight[e].empty() && drop(rng)) inflight[e].pop_back();
          inflight[e].push_back({at, rev});
        }
      }
      // The client reads the scene's exact state now and then, or when the tracker asks.
      if (anchor(rng) || tick == ticks + 2 * max_delay || tick == probe_at) {
        out.clear();
        tracker.on_anchor(rev, applied, out);
        check(out);
        probe_at = -1;
      }
      if (probe_when_wanted && probe_at < 0 && tracker.wants_anchor()) probe_at = tick + 1;
    }
    r.violations = tracker.violations();
    return r;
  }
};

TEST(MoveTracker, SimulatedOneEditorWithoutCoalescingMatchesExactly) {
  // A move is solved before the next is sent: no coalescing, so the bound is exact.
  Simulation sim;
  sim.send_p = 0.2;
  sim.solve_p = 1.0;
  sim.max_delay = 1;
  const auto r = sim.run(5000);
  EXPECT_GT(r.moves, 500u);
  EXPECT_EQ(r.matched, r.moves);
  EXPECT_EQ(r.exact, r.moves);
  EXPECT_EQ(r.early, 0u);
  EXPECT_EQ(r.violations, 0u);
}

TEST(MoveTracker, SimulatedCoalescingNeverUnderReports) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    for (int editors : {1, 2, 3}) {
      Simulation sim;
      sim.seed = seed;
      sim.editors = editors;
      sim.send_p = 0.5;
      sim.solve_p = 0.3;  // moves wait and are coalesced
      sim.drop_p = 0.3;
      sim.max_delay = 4;
      sim.anchor_p = 0.05;
      const auto r = sim.run(2000);
      EXPECT_EQ(r.early, 0u) << "seed " << seed << ", " << editors << " editors";
      EXPECT_EQ(r.violations, 0u);
      // The final anchor resolves every move.
      EXPECT_EQ(r.matched, r.moves) << "seed " << seed << ", " << editors << " editors";
    }
  }
}

TEST(MoveTracker, SimulatedProbingWhenAskedKeepsMostMatchesExact) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    for (int editors : {1, 2}) {
      Simulation sim;
      sim.seed = seed;
      sim.editors = editors;
      sim.send_p = 0.3;
      sim.solve_p = 0.5;
      sim.max_delay = 2;
      sim.probe_when_wanted = true;
      const auto r = sim.run(2000);
      EXPECT_EQ(r.early, 0u);
      EXPECT_EQ(r.violations, 0u);
      EXPECT_EQ(r.matched, r.moves);
      EXPECT_GT(r.exact, r.moves * 8 / 10) << "seed " << seed << ", " << editors << " editors";
    }
  }
}

TEST(MoveTracker, SimulatedWithoutAnchorsStillNeverUnderReports) {
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    Simulation sim;
    sim.seed = seed;
    sim.editors = 2;
    sim.solve_p = 0.4;
    sim.anchor_p = 0.0;  // only the final one
    const auto r = sim.run(1000);
    EXPECT_EQ(r.early, 0u);
    EXPECT_EQ(r.violations, 0u);
  }
}

}  // namespace
}  // namespace stance::load
