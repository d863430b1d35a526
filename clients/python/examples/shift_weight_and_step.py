#!/usr/bin/env python3
"""Shift weight and step: the figure shifts its weight onto its left foot, lifts the right heel,
steps the right foot forward, puts the heel down and shifts its weight between the feet.

    python3 examples/shift_weight_and_step.py --url ws://127.0.0.1:8080/ws --step 0.3

Each step is one manipulation (one answer with the solved frame); the script prints the balance
of each and checks, with pose.get, that the right foot landed --step forward, the left foot did
not move and the centre of mass ends over the support polygon.
"""

from __future__ import annotations

from typing import Any, Dict, List

from _common import arguments, mm, run

import stance

FEET = ("left_ball", "left_heel", "right_ball", "right_heel")


def report(what: str, edit: stance.Edit) -> Dict[str, Any]:
    """Prints one step's balance; returns it for the summary."""
    f = edit.frame
    print(f"{what:<34} rev {edit.rev:>3}  COM ({f.com[0]:+.3f}, {f.com[2]:+.3f})  "
          f"inside {str(f.balance.inside):<5}  margin {mm(f.balance.margin):>10}  "
          f"{f.solve.status}")
    return {"step": what, "rev": edit.rev, "inside": f.balance.inside,
            "margin": f.balance.margin, "com": list(f.com)}


def midpoint(a: stance.Vec3, b: stance.Vec3) -> stance.Vec3:
    return ((a[0] + b[0]) / 2, 0.0, (a[2] + b[2]) / 2)


def over(point: stance.Vec3, com: stance.Vec3) -> stance.Vec3:
    """A move_com position over a floor point at the COM's current height (a different height
    would also raise or lower the centre of mass)."""
    return (point[0], com[1], point[2])


def main(args: Any) -> Dict[str, Any]:
    with stance.connect(args.url, args.token, timeout=args.timeout) as s:
        scene = s.scene_create("shift weight and step").id
        print(f"scene {scene} on {s.hello.server}")
        before = s.pose_get(scene, FEET)
        left_foot = midpoint(before.position("left_ball"), before.position("left_heel"))
        steps: List[Dict[str, Any]] = []

        # Weight onto the left foot: the balance point moves over the middle of its sole.
        steps.append(report("weight onto the left foot",
                            s.manipulate_move_com(scene, position=over(left_foot,
                                                                       before.frame.com))))
        steps.append(report("lift the right heel",
                            s.manipulate_raise_heel(scene, "right", args.heel)))
        # Straight forward: the sole keeps the heading it has (a free heading could twist it).
        heading = s.behavior_get(scene).feet["right"].heading
        steps.append(report(f"right foot {args.step:.2f} m forward",
                            s.manipulate_move_foot(scene, "right", delta=(0, 0, args.step),
                                                   heading=heading)))
        steps.append(report("right heel down", s.manipulate_raise_heel(scene, "right", 0.0)))

        now = s.pose_get(scene, FEET)
        between = midpoint(midpoint(now.position("left_ball"), now.position("left_heel")),
                           midpoint(now.position("right_ball"), now.position("right_heel")))
        last = s.manipulate_move_com(scene, position=over(between, now.frame.com))
        steps.append(report("weight between the feet", last))

        after = s.pose_get(scene, FEET)
        step_error = max(
            stance.distance(after.position(f), tuple(p + d for p, d in zip(before.position(f),
                                                                           (0, 0, args.step))))
            for f in ("right_ball", "right_heel"))
        left_motion = max(stance.distance(after.position(f), before.position(f))
                          for f in ("left_ball", "left_heel"))
        final = after.frame
        print(f"right foot {mm(step_error)} from its goal; left foot moved {mm(left_motion)}; "
              f"balance inside {final.balance.inside}, error {mm(final.balance.error)}")

    ok = (step_error <= args.tolerance and left_motion <= args.tolerance
          and final.balance.inside)
    return {
        "ok": ok,
        "scene": scene,
        "step": args.step,
        "step_error": step_error,
        "left_motion": left_motion,
        "balance_inside": final.balance.inside,
        "balance_point": list(between),
        "steps": steps,
    }


if __name__ == "__main__":
    parser = arguments(__doc__.split("\n\n")[0])
    parser.add_argument("--step", type=float, default=0.3,
                        help="how far the right foot steps forward, m (default: %(default)s)")
    parser.add_argument("--heel", type=float, default=0.35,
                        help="heel lift before the step, rad (default: %(default)s)")
    parser.add_argument("--tolerance", type=float, default=0.005,
                        help="largest accepted foot error, m (default: 5 mm)")
    run(main, parser)
