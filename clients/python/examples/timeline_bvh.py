#!/usr/bin/env python3
"""Build a timeline and export BVH: the figure reaches forward with its right hand, bends its
torso, then takes a step with its right foot — three actions and a step macro on the scene's
timeline — plays it and writes it as a BVH file that Blender or any motion tool imports.

    python3 examples/timeline_bvh.py --url ws://127.0.0.1:8080/ws --output reach-and-step.bvh

It prints the timeline's global picture (the actions per body part), checks with clock.seek and
pose.get that the hand is at its target when the reach ends, plays the sequence (counting the
frames that come while it plays) and exports it at --fps.
"""

from __future__ import annotations

import os
from typing import Any, Dict

from _common import arguments, mm, run

import stance

FEET = ("left_ball", "left_heel", "right_ball", "right_heel")


def print_picture(timeline: stance.Timeline) -> None:
    """The global picture of the sequence, as a UI draws it: one track per body part."""
    picture = timeline.picture
    print(f"timeline: {timeline.duration:.2f} s at {picture.get('frame_rate', 0):g} Hz, "
          f"cross-fade {'on' if picture.get('cross_fade') else 'off'}")
    for track in picture.get("tracks", []):
        items = ", ".join(f"#{i['id']} {i['kind']} {i['start']:.2f}-{i['end']:.2f} s"
                          f"{' (lane ' + str(i['lane']) + ')' if i.get('lane') else ''}"
                          for i in track["items"])
        print(f"  {track['body_part']:<12} {items}")


def main(args: Any) -> Dict[str, Any]:
    with stance.connect(args.url, args.token, timeout=args.timeout) as s:
        scene = s.scene_create("timeline and bvh").id
        print(f"scene {scene} on {s.hello.server}")
        rest = s.pose_get(scene, ("chest",) + FEET)
        chest = rest.position("chest")

        # 0-1 s: the right palm goes forward to shoulder height, easing in and out.
        reach_target = (chest[0] - 0.22, chest[1] + 0.02, chest[2] + 0.40)
        reach = s.action_create(scene, "reach", 0.0, 1.0, site="right_palm",
                                position=reach_target, profile="ease_in_out", label="reach")
        # 1-2 s: the torso bends forward; the reach, ended, holds the hand's goal no longer.
        s.action_create(scene, "bend_torso", 1.0, 2.0, bend=(args.bend, 0.0, 0.0),
                        distribution="whole_spine", profile="ease_in_out", label="bow")
        # 2-4 s: a step forward with the right foot (five actions: weight over, lift, move,
        # place, re-centre).
        step = s.macro_step(scene, "right", direction="front", distance=args.step, start=2.0,
                            duration=2.0)
        timeline = s.action_list(scene)
        print_picture(timeline)

        # The timeline at the end of the reach: the hand is at its target.
        seek = s.clock_seek(scene, reach.action.end)
        at_reach = s.pose_get(scene, ["right_palm"])
        reach_error = stance.distance(at_reach.position("right_palm"), reach_target)
        print(f"at t = {seek.clock.t:.2f} s the right palm is {mm(reach_error)} from its target")

        # Play it all, faster than real time, watching the frames as they come.
        frames = 0
        with s.frames(scene, max_hz=120, fields=["com", "balance"]) as sub:
            s.clock_play(scene, from_=0.0, rate=args.rate)
            stopped = s.wait_stopped(scene, timeout=timeline.duration / args.rate + 30)
            while sub.pending():
                sub.next()
                frames += 1
        print(f"played {timeline.duration:.2f} s at rate {args.rate:g}: {frames} frames received, "
              f"stopped at t = {stopped.clock.t:.2f} s")
        end = s.pose_get(scene, FEET)
        step_done = stance.distance(end.position("right_ball"), rest.position("right_ball"))
        print(f"the right foot stepped {step_done:.3f} m; balance inside "
              f"{end.frame.balance.inside}")

        export = s.scene_export(scene, "bvh", fps=args.fps)
        output = args.output or f"stance-{scene}.bvh"
        export.save(output)
        print(f"wrote {output}: {export.frames} frames at {export.fps:g} fps "
              f"({export.start:.2f}-{export.end:.2f} s), rotations {export.channels}")
        s.clock_freeze(scene)

    ok = (reach_error <= args.tolerance and not stopped.clock.playing
          and abs(stopped.clock.t - timeline.duration) < 1e-6
          and abs(step_done - args.step) <= 0.02 and export.frames >= 2)
    return {
        "ok": ok,
        "scene": scene,
        "actions": [a.id for a in timeline.actions],
        "step_actions": [a.id for a in step.actions],
        "duration": timeline.duration,
        "reach_target": list(reach_target),
        "reach_end": reach.action.end,
        "reach_error": reach_error,
        "frames_received": frames,
        "stopped_at": stopped.clock.t,
        "step_done": step_done,
        "output": os.path.abspath(output),
        "fps": export.fps,
        "frames": export.frames,
        "from": export.start,
        "to": export.end,
    }


if __name__ == "__main__":
    parser = arguments(__doc__.split("\n\n")[0])
    parser.add_argument("--output", help="the BVH file to write (default: stance-<scene>.bvh)")
    parser.add_argument("--fps", type=float, default=30.0, help="BVH frames per second")
    parser.add_argument("--bend", type=float, default=0.3, help="the bow, rad")
    parser.add_argument("--step", type=float, default=0.25, help="step length, m")
    parser.add_argument("--rate", type=float, default=4.0,
                        help="playback speed, timeline seconds per second (default: %(default)s)")
    parser.add_argument("--tolerance", type=float, default=0.005,
                        help="largest accepted hand error at the end of the reach, m")
    run(main, parser)
