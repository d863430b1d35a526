#!/usr/bin/env python3
"""Bend and reach: the figure bends its torso forward, then reaches its right hand down and
forward to a point in front of it, standing balanced on both feet.

    python3 examples/bend_and_reach.py --url ws://127.0.0.1:8080/ws

Creates a scene of its own (kept afterwards, so a viewer can look at it), bends the whole spine
forward, adds a position goal on the right palm and checks, with pose.get, that the palm reached
the goal within --tolerance and that neither foot moved.
"""

from __future__ import annotations

from typing import Any, Dict

from _common import arguments, mm, run

import stance

FEET = ("left_ball", "left_heel", "right_ball", "right_heel")


def main(args: Any) -> Dict[str, Any]:
    goal = tuple(args.goal)
    with stance.connect(args.url, args.token, timeout=args.timeout) as s:
        scene = s.scene_create("bend and reach").id
        print(f"scene {scene} on {s.hello.server}")
        feet_before = s.pose_get(scene, FEET).sites

        bend = s.manipulate_bend_torso(scene, forward=args.bend, distribution="whole_spine")
        print(f"bent forward {args.bend:.2f} rad: rev {bend.rev}, "
              f"solve {bend.frame.solve.status}, COM height {bend.frame.com[1]:.3f} m")

        reach = s.constraint_add(scene, "position", "right_palm", position=goal,
                                 name="reach", weight=args.weight)
        frame = reach.frame
        print(f"reaching to {goal}: rev {reach.rev}, solve {frame.solve.status} in "
              f"{frame.solve.iterations} iterations, balance inside {frame.balance.inside} "
              f"(margin {mm(frame.balance.margin)})")

        pose = s.pose_get(scene, ("right_palm",) + FEET)
        hand_error = stance.distance(pose.position("right_palm"), goal)
        foot_motion = max(stance.distance(pose.position(f), feet_before[f].position) for f in FEET)
        print(f"right palm {mm(hand_error)} from the goal; feet moved at most {mm(foot_motion)}")

    ok = hand_error <= args.tolerance and foot_motion <= args.tolerance
    if not ok:
        print("the reach missed its goal")
    return {
        "ok": ok,
        "scene": scene,
        "constraint": reach.constraint.id,
        "goal": list(goal),
        "hand_error": hand_error,
        "foot_motion": foot_motion,
        "balance_inside": frame.balance.inside,
        "rev": reach.rev,
    }


if __name__ == "__main__":
    parser = arguments(__doc__.split("\n\n")[0])
    parser.add_argument("--bend", type=float, default=0.5,
                        help="forward bend of the torso, rad (default: %(default)s)")
    parser.add_argument("--goal", type=float, nargs=3, default=(-0.25, 0.85, 0.45),
                        metavar=("X", "Y", "Z"),
                        help="where the right palm goes, m, world (default: %(default)s)")
    parser.add_argument("--weight", type=float, default=1.0, help="the reach's weight")
    parser.add_argument("--tolerance", type=float, default=0.005,
                        help="largest accepted hand error and foot motion, m (default: 5 mm)")
    run(main, parser)
