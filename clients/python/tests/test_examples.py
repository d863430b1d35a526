"""Every example script, run as a subprocess against a live stance-server; each test then checks
the example's effect on the server independently, through its own connection (pose.get,
constraint.list, behavior.get, scene.undo), against a fresh scene's rest posture."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any, Dict, List, Tuple

import pytest

import stance

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
FEET = ("left_ball", "left_heel", "right_ball", "right_heel")
MM = 0.001


def run_example(server, name: str, *args: str, token: Any = True,
                url: str = "") -> Tuple[subprocess.CompletedProcess, Dict[str, Any]]:
    """Runs examples/<name> with --json; returns the process and its JSON summary (or {})."""
    command = [sys.executable, str(EXAMPLES / name), "--url", url or server.url, "--json",
               "--timeout", "30", *args]
    if token is True:
        command += ["--token", server.token]
    elif token:
        command += ["--token", token]
    env = {k: v for k, v in os.environ.items() if k not in ("STANCE_URL", "STANCE_TOKEN")}
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    proc = subprocess.run(command, capture_output=True, text=True, timeout=180, env=env)
    summary: Dict[str, Any] = {}
    lines = proc.stdout.strip().splitlines()
    if lines and lines[-1].startswith("{"):
        summary = json.loads(lines[-1])
    return proc, summary


def explain(proc: subprocess.CompletedProcess, server) -> str:
    return (f"exit {proc.returncode}\n--- stdout\n{proc.stdout}\n--- stderr\n{proc.stderr}"
            f"\n--- server\n{server.log()}")


@pytest.fixture(scope="module")
def rest(live_server) -> Dict[str, stance.Vec3]:
    """Where the feet of a fresh scene's figure are (the rest posture)."""
    with live_server.connect() as s:
        scene = s.scene_create("rest reference").id
        pose = s.pose_get(scene, FEET)
        s.scene_delete(scene)
    return {f: pose.position(f) for f in FEET}


def test_bend_and_reach(live_server, rest):
    proc, summary = run_example(live_server, "bend_and_reach.py")
    assert proc.returncode == 0, explain(proc, live_server)
    assert summary["ok"] is True
    assert "right palm" in proc.stdout
    goal = summary["goal"]
    with live_server.connect() as s:
        scene = summary["scene"]
        pose = s.pose_get(scene, ("right_palm",) + FEET)
        assert stance.distance(pose.position("right_palm"), goal) <= 5 * MM
        for foot in FEET:
            assert stance.distance(pose.position(foot), rest[foot]) <= 5 * MM, foot
        assert pose.frame.balance.inside
        (reach,) = s.constraint_list(scene)
        assert (reach.kind, reach.site) == ("position", "right_palm")
        assert reach.target["position"] == pytest.approx(goal)
        behaviors = s.behavior_get(scene)
        assert behaviors.bend.active and behaviors.bend.forward == pytest.approx(0.5)
        # The torso really bent: the chest is pitched forward most of the bend (the rest is in
        # the neck) and the head is well ahead of where it stands at rest (z = 0).
        bent = s.pose_get(scene, ["chest", "head_vertex"])
        qx, qy, qz, qw = bent.sites["chest"].orientation
        pitch = 2 * math.atan2(qx, qw)
        assert 0.35 < pitch < 0.5 and abs(qy) < 0.05 and abs(qz) < 0.05
        assert bent.position("head_vertex")[2] > 0.15
        s.scene_delete(scene)


def test_shift_weight_and_step(live_server, rest):
    proc, summary = run_example(live_server, "shift_weight_and_step.py", "--step", "0.3")
    assert proc.returncode == 0, explain(proc, live_server)
    assert summary["ok"] is True
    assert [st["step"] for st in summary["steps"]][0] == "weight onto the left foot"
    with live_server.connect() as s:
        scene = summary["scene"]
        pose = s.pose_get(scene, FEET)
        for foot in ("right_ball", "right_heel"):
            expected = (rest[foot][0], rest[foot][1], rest[foot][2] + 0.3)
            assert stance.distance(pose.position(foot), expected) <= 5 * MM, foot
        for foot in ("left_ball", "left_heel"):
            assert stance.distance(pose.position(foot), rest[foot]) <= 5 * MM, foot
        frame = pose.frame
        assert frame.balance.inside and frame.balance.margin > 0
        # The centre of mass ends over the balance point between the feet.
        point = summary["balance_point"]
        assert stance.distance((frame.com[0], 0, frame.com[2]), point) <= 5 * MM
        b = s.behavior_get(scene)
        assert b.feet["right"].heel_raise == 0.0
        assert b.balance.mode == "fixed"
        # While the weight was on the left foot the COM was over it: left of the midline.
        first = summary["steps"][0]
        assert first["inside"] and first["com"][0] > rest["left_ball"][0] - 0.06
        s.scene_delete(scene)


def test_wave_while_balanced(live_server, rest):
    proc, summary = run_example(live_server, "wave_while_balanced.py", "--seconds", "1.5")
    assert proc.returncode == 0, explain(proc, live_server)
    assert summary["ok"] is True
    assert summary["all_inside"] is True
    assert summary["frames"] >= 5, "the subscription delivered frames while waving"
    revs = summary["frame_revs"]
    assert revs == sorted(revs) and revs[-1] >= summary["final_rev"]
    with live_server.connect() as s:
        scene = summary["scene"]
        pose = s.pose_get(scene, ("right_palm",) + FEET)
        assert stance.distance(pose.position("right_palm"), summary["last_goal"]) <= 5 * MM
        for foot in FEET:
            assert stance.distance(pose.position(foot), rest[foot]) <= 5 * MM, foot
        (wave,) = s.constraint_list(scene)
        assert wave.target["position"] == pytest.approx(summary["last_goal"])
        raised_at = s.scene_get(scene)
        # The whole drag is one undo step: one undo brings the goal back to where it was raised.
        s.scene_undo(scene)
        (before_drag,) = s.constraint_list(scene)
        assert before_drag.target["position"] == pytest.approx(summary["centre"])
        s.scene_undo(scene)
        assert s.constraint_list(scene) == [], "the second undo removes the constraint"
        assert raised_at.rev >= summary["final_rev"]
        s.scene_delete(scene)


TIMELINE_METHODS = ("action.create", "action.list", "macro.step", "clock.seek", "clock.play",
                    "clock.get", "clock.freeze", "scene.export")


def read_bvh(text: str) -> Tuple[int, float, List[List[float]], int]:
    """(frames, frame time, the rows of channel values, channels per row) of a BVH text."""
    head, motion = text.split("MOTION\n")
    channels = sum(int(line.split()[1]) for line in head.splitlines()
                   if line.strip().startswith("CHANNELS"))
    lines = motion.strip().splitlines()
    frames = int(lines[0].split(":")[1])
    frame_time = float(lines[1].split(":")[1])
    rows = [[float(x) for x in line.split()] for line in lines[2:]]
    return frames, frame_time, rows, channels


def test_timeline_and_bvh(live_server, rest, tmp_path):
    with live_server.connect() as s:
        missing = [m for m in TIMELINE_METHODS if not s.supports(m)]
    assert not missing, (f"the server does not offer {', '.join(missing)} "
                         f"(server.hello capabilities.methods)")
    out = tmp_path / "reach-and-step.bvh"
    proc, summary = run_example(live_server, "timeline_bvh.py", "--output", str(out))
    assert proc.returncode == 0, explain(proc, live_server)
    assert summary["ok"] is True
    assert Path(summary["output"]) == out

    # The file: a hierarchy rooted at the pelvis, the frames and frame time announced.
    text = out.read_text()
    assert text.startswith("HIERARCHY\nROOT pelvis")
    frames, frame_time, rows, channels = read_bvh(text)
    assert frames == summary["frames"] == len(rows)
    assert frame_time == pytest.approx(1 / summary["fps"], rel=1e-6)
    assert all(len(r) == channels for r in rows)
    assert frames == pytest.approx((summary["to"] - summary["from"]) * summary["fps"] + 1, abs=1)

    with live_server.connect() as s:
        scene = summary["scene"]
        timeline = s.action_list(scene)
        assert [a.id for a in timeline.actions] == summary["actions"]
        kinds = [a.kind for a in timeline.actions]
        assert kinds[:2] == ["reach", "bend_torso"] and len(summary["step_actions"]) == 5
        assert timeline.duration == pytest.approx(4.0)
        tracks = {t["body_part"] for t in timeline.picture["tracks"]}
        assert {"right_palm", "torso", "right_foot", "com"} <= tracks
        # The clock was left frozen: the scene shows its interactive posture (the rest).
        clock = s.clock_get(scene).clock
        assert clock.mode == "frozen" and not clock.playing
        # The timeline at the end of the reach: the hand at its target, the balls of the feet
        # where they were and the soles flat on the floor (the free foot may twist about its
        # ball: its heading is free).
        s.clock_seek(scene, summary["reach_end"])
        at = s.pose_get(scene, ("right_palm",) + FEET)
        assert stance.distance(at.position("right_palm"), summary["reach_target"]) <= 5 * MM
        for foot in ("left_ball", "right_ball"):
            assert stance.distance(at.position(foot), rest[foot]) <= 5 * MM, foot
        for foot in FEET:
            assert abs(at.position(foot)[1]) <= 1 * MM, foot
        # The first BVH frame is the timeline at its start, the last at its end: the root
        # position channels are the pelvis's world position (m).
        start = s.clock_seek(scene, summary["from"]).frame
        assert rows[0][:3] == pytest.approx(list(start.root.position), abs=1e-6)
        end = s.clock_seek(scene, summary["to"]).frame
        assert rows[-1][:3] == pytest.approx(list(end.root.position), abs=1e-6)
        stepped = s.pose_get(scene, ["right_ball"]).position("right_ball")
        assert stepped[2] - rest["right_ball"][2] == pytest.approx(0.25, abs=0.02)
        s.clock_freeze(scene)
        s.scene_delete(scene)


# ---- failure paths: clean messages and exit codes, no tracebacks ----------------------------


def test_example_without_the_token_exits_2_with_the_reason(live_server):
    proc, summary = run_example(live_server, "bend_and_reach.py", token=None)
    assert proc.returncode == 2, explain(proc, live_server)
    assert "401" in proc.stderr and "Traceback" not in proc.stderr
    assert summary == {}


def test_example_without_a_server_exits_2(live_server):
    import socket

    with socket.socket() as bound:  # bound, not listening: refused
        bound.bind(("127.0.0.1", 0))
        url = f"ws://127.0.0.1:{bound.getsockname()[1]}/ws"
        proc, _ = run_example(live_server, "shift_weight_and_step.py", url=url)
    assert proc.returncode == 2, explain(proc, live_server)
    assert "cannot connect" in proc.stderr and "Traceback" not in proc.stderr


def test_unreachable_goal_exits_1(live_server):
    proc, summary = run_example(live_server, "bend_and_reach.py", "--goal", "-0.3", "2.6", "1.5")
    assert proc.returncode == 1, explain(proc, live_server)
    assert summary["ok"] is False and summary["hand_error"] > 0.05
    assert "missed" in proc.stdout


def test_bad_argument_is_the_servers_field_error(live_server):
    proc, _ = run_example(live_server, "bend_and_reach.py", "--weight", "-1")
    assert proc.returncode == 2, explain(proc, live_server)
    assert "weight" in proc.stderr and "invalid_params" in proc.stderr
    assert "Traceback" not in proc.stderr


def _examples() -> List[str]:
    return sorted(p.name for p in EXAMPLES.glob("*.py") if not p.name.startswith("_"))


def test_every_example_has_a_test():
    tested = {"bend_and_reach.py", "shift_weight_and_step.py", "wave_while_balanced.py",
              "timeline_bvh.py"}
    assert set(_examples()) == tested
