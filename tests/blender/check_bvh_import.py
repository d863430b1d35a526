#!/usr/bin/env python3
"""Blender imports Stance's BVH upright, facing forward, moving as the solver moved (issue #4).

    check_bvh_import.py STANCE_SERVER [BLENDER]

Starts the server (a free port, a temporary data directory), makes a timeline with the macros
(a step forward with the right foot, then a turn to the left), exports it with `scene.export`
and imports the file into Blender (`blender -b`, read_in_blender.py) with the importer's
defaults; the same export in centimetres is imported with Scale 0.01 (what bvh.hpp tells
users). The reference is the server's own posture: every frame time is sought and its frame
read with every segment's world pose (a joint's centre is its child segment's origin). Checks
(on both imports):

  - Blender's armature has one bone per figure joint plus the root, parented as the figure is;
  - at every frame, every bone's head is within 1 mm of the solver's joint centre mapped the way
    the importer's defaults map axes (BVH +Y up -> Blender +Z, BVH +Z -> Blender -Y);
  - the figure stands upright (head ~ stature above the floor, ankles near it) and faces
    Blender's front (toes towards -Y, the view from the Front), its left on +X;
  - the step shows: the right ankle ends ~0.3 m further forward than it started.
"""
import json
import os
import re
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1] / "clients" / "python"))
import stance  # noqa: E402

FPS = 10
STEP = dict(foot="right", direction="front", distance=0.3, start=0.0, duration=2.0)
TURN = dict(angle=0.5, start=2.0, duration=2.0)
END = 4.0
TOLERANCE_M = 1e-3
failures = []


def check(ok, message):
    if not ok:
        failures.append(message)
    return ok


def to_blender(p):
    """The importer's default axis conversion (Forward -Z, Up Y): (x, y, z) -> (x, -z, y)."""
    return (p[0], -p[2], p[1])


def start_server(binary, data_dir):
    process = subprocess.Popen([binary, "--port", "0", "--data-dir", data_dir, "--token", "blender"],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    found, output = [], []

    def drain():
        for line in process.stdout:
            output.append(line)
            m = re.search(r"ws://[0-9A-Za-z.:\[\]-]+/ws", line)
            if m and not found:
                found.append(m.group(0))

    threading.Thread(target=drain, daemon=True).start()
    deadline = time.monotonic() + 30
    while not found and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.05)
    if not found:
        process.kill()
        sys.exit("stance-server printed no URL:\n" + "".join(output))
    return process, found[0]


def reference_and_bvh(url, directory):
    """The joint centres the server solves at every exported frame time, and the export in metres
    and in centimetres (file paths)."""
    with stance.connect(url, "blender", timeout=60) as client:
        scene = client.scene_create("blender-import").id
        client.macro_step(scene, **STEP)
        client.macro_turn(scene, **TURN)
        files = {}
        for units in ("m", "cm"):
            export = client.scene_export(scene, "bvh", fps=FPS, from_=0.0, to=END, units=units)
            files[units] = os.path.join(directory, f"step-{units}.bvh")
            export.save(files[units])
        figure = client.figure_describe(scene)
        segment_index = {name: i for i, name in enumerate(figure.segment_names)}
        # A BVH node is the root segment (ROOT) or a joint, placed at its child segment's origin.
        node_segment = {figure.root_segment: figure.root_segment}
        node_parent = {figure.root_segment: None}
        segment_node = {figure.root_segment: figure.root_segment}
        for joint in figure.raw["joints"]:
            node_segment[joint["name"]] = joint["child"]
            segment_node[joint["child"]] = joint["name"]
        for joint in figure.raw["joints"]:
            node_parent[joint["name"]] = segment_node[joint["parent"]]
        frames = []
        with client.frames(scene, fields=["segments"]) as sub:
            for f in range(export.frames):
                t = f / FPS
                client.clock_seek(scene, t)
                frame = sub.wait_for(lambda fr: abs(fr.t - t) < 1e-9, timeout=60)
                frames.append({node: frame.segments[segment_index[seg]][:3]
                               for node, seg in node_segment.items()})
        stature = figure.parameters["stature"]
    return frames, node_parent, stature, files


def import_in_blender(blender, bvh, scale=None):
    """What Blender's importer made of `bvh` (read_in_blender.py's report)."""
    out = bvh + ".json"
    command = [blender, "-b", "--factory-startup", "--python-exit-code", "1",
               "--python", str(HERE / "read_in_blender.py"), "--", bvh, out]
    if scale is not None:
        command.append(str(scale))
    run = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                         timeout=300)
    if run.returncode != 0 or not os.path.exists(out):
        sys.exit(f"blender failed on {os.path.basename(bvh)} (exit {run.returncode}):\n"
                 f"{run.stdout[-4000:]}")
    with open(out) as f:
        return json.load(f)


def check_import(label, read, reference, parents, stature):
    """The checks of the module's docstring on one import; returns the worst joint error, m."""
    check(read["import"] == ["FINISHED"], f"{label}: the import did not finish: {read['import']}")
    check(read["armatures"] == 1, f"{label}: {read['armatures']} armatures imported, expected 1")
    bones = read.get("bones", {})
    check(bones == parents, f"{label}: Blender's bones and parents differ from the figure's joint "
          f"tree: missing {sorted(set(parents) - set(bones))}, extra "
          f"{sorted(set(bones) - set(parents))}, other parent "
          f"{sorted(n for n in parents if n in bones and bones[n] != parents[n])}")
    if not check(len(read["frames"]) == len(reference),
                 f"{label}: Blender shows {len(read['frames'])} frames, the export has "
                 f"{len(reference)}"):
        return float("inf")

    worst, where = 0.0, None
    for f, (ref, got) in enumerate(zip(reference, read["frames"])):
        for node, p in ref.items():
            if node not in got:
                continue  # reported above as a missing bone
            e = sum((a - b) ** 2 for a, b in zip(to_blender(p), got[node])) ** 0.5
            if e > worst:
                worst, where = e, (f, node)
    check(worst <= TOLERANCE_M, f"{label}: a bone is {worst * 1000:.3f} mm from the solver's joint "
          f"(frame, joint: {where}): more than 1 mm")

    first = read["frames"][0]
    top = max(p[2] for p in first.values())
    check(top > 0.8 * stature, f"{label}: the highest joint is at {top:.3f} m: not standing "
          f"upright (stature {stature:.3f} m, Blender's Z is up)")
    for side in ("left", "right"):
        ankle, toes = first[f"ankle_{side}"], first[f"toes_{side}"]
        check(ankle[2] < 0.15, f"{label}: the {side} ankle is {ankle[2]:.3f} m above the floor")
        check(toes[1] < ankle[1] - 0.05, f"{label}: the {side} foot points to Y "
              f"{toes[1] - ankle[1]:+.3f} m: not to Blender's front (-Y)")
    check(first["hip_left"][0] > first["hip_right"][0] + 0.1,
          f"{label}: the left hip is not on +X of the right: the figure does not face the front")
    # The step ends at t = 2 s (the turn follows); forward is Blender -Y.
    mid = read["frames"][int(round(STEP["duration"] * FPS))]
    advance = first["ankle_right"][1] - mid["ankle_right"][1]
    check(abs(advance - STEP["distance"]) < 0.02, f"{label}: the right ankle moved {advance:.3f} m "
          f"forward in the step, expected {STEP['distance']}")
    print(f"{label}: {len(read['frames'])} frames, {len(bones)} bones; worst bone head to solver "
          f"joint {worst * 1000:.4f} mm; highest joint {top:.3f} m up; step {advance:.3f} m forward")
    return worst


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    server_binary = sys.argv[1]
    blender = sys.argv[2] if len(sys.argv) > 2 else "blender"
    with tempfile.TemporaryDirectory(prefix="stance-blender-") as tmp:
        process, url = start_server(server_binary, os.path.join(tmp, "data"))
        try:
            reference, parents, stature, files = reference_and_bvh(url, tmp)
        finally:
            process.terminate()
            process.wait(15)
        check_import("metres, Scale 1.0 (the defaults)", import_in_blender(blender, files["m"]),
                     reference, parents, stature)
        check_import("centimetres, Scale 0.01", import_in_blender(blender, files["cm"], 0.01),
                     reference, parents, stature)
    if failures:
        print("FAILED:\n  " + "\n  ".join(failures))
        sys.exit(1)
    print("the BVH imports into Blender upright, facing the front, as solved: passed")


if __name__ == "__main__":
    main()
