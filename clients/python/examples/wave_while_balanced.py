#!/usr/bin/env python3
"""Wave a hand while balanced: the figure raises its right hand beside its head and waves it from
side to side, the centre of mass held over its feet all along.

    python3 examples/wave_while_balanced.py --url ws://127.0.0.1:8080/ws --seconds 2

The hand follows a goal the script drags with goal.move notifications (as a user dragging a
handle would: the server coalesces moves that come while it solves), and the script watches the
solved frames through a frames subscription. It checks that every frame kept the centre of mass
inside the support polygon, that the hand ended at the last goal and that the feet did not move.
"""

from __future__ import annotations

import math
import time
from typing import Any, Dict, List

from _common import arguments, mm, run

import stance

FEET = ("left_ball", "left_heel", "right_ball", "right_heel")


def main(args: Any) -> Dict[str, Any]:
    with stance.connect(args.url, args.token, timeout=args.timeout) as s:
        scene = s.scene_create("wave").id
        print(f"scene {scene} on {s.hello.server}")
        start = s.pose_get(scene, ("chest",) + FEET)
        chest = start.position("chest")
        # Beside and above the head, a little forward: the wave swings about this point.
        centre = (chest[0] - 0.30, chest[1] + 0.42, chest[2] + 0.12)
        hand = s.constraint_add(scene, "position", "right_palm", position=centre, name="wave")
        print(f"hand raised to {tuple(round(c, 3) for c in centre)}: "
              f"solve {hand.frame.solve.status}, balance inside {hand.frame.balance.inside}")
        cid = hand.constraint.id

        frames: List[stance.Frame] = []
        with s.frames(scene, max_hz=60, fields=["com", "balance", "solve"]) as sub:
            frames.append(sub.next())  # the current frame comes at once
            steps = max(1, int(args.seconds * args.rate))
            t0 = time.monotonic()
            goal = centre
            for i in range(1, steps + 1):
                phase = 2 * math.pi * args.frequency * i / args.rate
                goal = (centre[0] + args.amplitude * math.sin(phase), centre[1],
                        centre[2])
                s.goal_move(scene, cid, goal)  # a notification: no answer, no waiting
                while sub.pending():
                    frames.append(sub.next())
                time.sleep(max(0.0, t0 + i / args.rate - time.monotonic()))
            # The last move as a request: answered once a solve has included it.
            final_rev = s.goal_move(scene, cid, goal, wait=True)
            frames.append(sub.wait_for(lambda f: f.rev >= final_rev))
            while sub.pending():
                frames.append(sub.next())

        end = s.pose_get(scene, ("right_palm",) + FEET)
        hand_error = stance.distance(end.position("right_palm"), goal)
        foot_motion = max(stance.distance(end.position(f), start.position(f)) for f in FEET)
        inside = all(f.balance.inside for f in frames)
        worst_margin = min(f.balance.margin for f in frames)
        worst_error = max(f.balance.error for f in frames)
        print(f"{steps} moves, {len(frames)} frames: balance inside in all {inside}, "
              f"smallest margin {mm(worst_margin)}, largest balance error {mm(worst_error)}")
        print(f"hand {mm(hand_error)} from the last goal; feet moved at most {mm(foot_motion)}")

    ok = inside and hand_error <= args.tolerance and foot_motion <= args.tolerance
    return {
        "ok": ok,
        "scene": scene,
        "constraint": cid,
        "moves": steps,
        "frames": len(frames),
        "frame_revs": [f.rev for f in frames],
        "all_inside": inside,
        "min_margin": worst_margin,
        "max_balance_error": worst_error,
        "centre": list(centre),
        "last_goal": list(goal),
        "hand_error": hand_error,
        "foot_motion": foot_motion,
        "final_rev": final_rev,
    }


if __name__ == "__main__":
    parser = arguments(__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=2.0, help="how long to wave, s")
    parser.add_argument("--rate", type=float, default=30.0, help="goal moves per second")
    parser.add_argument("--frequency", type=float, default=1.0, help="waves per second, Hz")
    parser.add_argument("--amplitude", type=float, default=0.12,
                        help="half the side-to-side swing, m (default: %(default)s)")
    parser.add_argument("--tolerance", type=float, default=0.005,
                        help="largest accepted hand error and foot motion, m (default: 5 mm)")
    run(main, parser)
