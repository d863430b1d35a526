#!/usr/bin/env python3
"""Writes the seed corpora and dictionaries of the fuzz targets (tests/fuzz), from what the
repository already holds, so that no corpus is committed:

  <out>/protocol/      one seed per request example of protocol/examples and examples/invalid
                       (compacted to one line: protocol_fuzz reads one message per line), plus
                       sequences of examples that build state (constraints then goal moves,
                       actions then the clock, manipulations then undo, ...)
  <out>/figure/        the committed figure files, the output of stance-figure for a few bodies
                       when its path is given, and small figures cut from the human figure
  <out>/protocol.dict  method names, field names and enumerated values of protocol/schema
  <out>/figure.dict    the figure file's keys and DOF kinds

Usage: make_corpus.py --source <repo> --out <dir> [--stance-figure <program>]
"""

import argparse
import copy
import hashlib
import json
import pathlib
import shutil
import subprocess
import sys

# Chains of example stems (protocol/examples/<stem>.json) sent as one input each. Their ids
# (scene s2, constraint 1, action 1, subscription 1) are the ones a fresh service hands out.
SEQUENCES = [
    ["constraint.add.request", "constraint.update.request", "goal.move.request",
     "goal.move.request.notification", "constraint.list.request", "scene.undo.request",
     "scene.redo.request"],
    ["constraint.add.request.pose", "constraint.add.request.aim",
     "constraint.add.request.dof_value", "goal.move.request", "constraint.remove.request",
     "pose.get.request"],
    ["frames.subscribe.request", "constraint.add.request", "goal.move.request.notification",
     "goal.move.request", "frames.unsubscribe.request"],
    ["behavior.set.request", "behavior.set.request.bend", "manipulate.bend_torso.request",
     "manipulate.rotate_pelvis.request", "manipulate.move_com.request", "scene.undo.request",
     "behavior.get.request"],
    ["manipulate.move_com.request.position", "manipulate.rise_onto_toes.request",
     "manipulate.move_foot.request", "manipulate.raise_heel.request",
     "manipulate.reset.request", "pose.set.request"],
    ["action.create.request", "action.create.request.bend_torso",
     "action.create.request.constraint", "action.update.request", "timeline.set.request",
     "clock.play.request", "clock.seek.request", "clock.step.request", "clock.pause.request"],
    ["action.create.request", "clock.play.request.no_loop", "clock.freeze.request",
     "action.delete.request", "action.list.request", "scene.export.request"],
    ["macro.shift_weight.request", "macro.step.request", "macro.turn.request",
     "scene.undo.request", "scene.get.request"],
    ["scene.create.request", "scene.list.request", "figure.describe.request",
     "scene.delete.request", "scene.get.request"],
]


def compact(message):
    return json.dumps(message, separators=(",", ":"), ensure_ascii=False)


def write_seed(directory, text):
    data = text.encode("utf-8")
    name = hashlib.sha1(data).hexdigest()
    (directory / name).write_bytes(data)


def without_rev(message):
    message = copy.deepcopy(message)
    if isinstance(message.get("params"), dict):
        message["params"].pop("rev", None)
    return message


def protocol_seeds(source, out):
    examples = source / "protocol" / "examples"
    out.mkdir(parents=True, exist_ok=True)
    count = 0
    for path in sorted(examples.glob("*.request*.json")) + sorted(
            (examples / "invalid").glob("*.request*.json")):
        write_seed(out, compact(json.loads(path.read_text())))
        count += 1
    for chain in SEQUENCES:
        lines = []
        for stem in chain:
            path = examples / (stem + ".json")
            if not path.exists():
                print(f"make_corpus: {path} is missing; left out of a sequence", file=sys.stderr)
                continue
            lines.append(compact(without_rev(json.loads(path.read_text()))))
        write_seed(out, "\n".join(lines))
        count += 1
    return count


def schema_tokens(source):
    tokens = set()

    def walk(node):
        if isinstance(node, dict):
            for key in node.get("properties", {}):
                tokens.add(key)
            for value in node.get("enum", []):
                if isinstance(value, str):
                    tokens.add(value)
            if isinstance(node.get("const"), str):
                tokens.add(node["const"])
            for value in node.values():
                walk(value)
        elif isinstance(node, list):
            for value in node:
                walk(value)

    for path in sorted((source / "protocol" / "schema").glob("*.json")):
        stem = path.name[: -len(".json")]
        for suffix in (".request", ".response"):
            if stem.endswith(suffix):
                tokens.add(stem[: -len(suffix)])
        walk(json.loads(path.read_text()))
    tokens.update(["jsonrpc", "2.0", "id", "method", "params", "scene", "default", "s2"])
    return tokens


# Numbers at the edges: of double range, of the integer types, of zero; each written as is.
NUMBERS = ["0", "-0", "-0.0", "1e-320", "1e308", "-1e308", "1.7976931348623157e308", "1e309",
           "2147483648", "4294967296", "9007199254740993", "18446744073709551615",
           "18446744073709551616", "-9223372036854775809", "3.141592653589793", "1e-9"]


def write_dict(path, tokens):
    with path.open("w") as f:
        for token in sorted(tokens):
            escaped = token.replace("\\", "\\\\").replace('"', '\\"')
            f.write(f'"{escaped}"\n')
            f.write(f'"\\"{escaped}\\""\n')  # the quoted form, as it appears in the JSON
        for number in NUMBERS:
            f.write(f'"{number}"\n')


def cut_figure(figure, depth):
    """The part of `figure` within `depth` joints of its root segment (sites on those segments;
    no groups, whose names would dangle)."""
    keep = {figure["root_segment"]}
    joints = []
    frontier = {figure["root_segment"]}
    for _ in range(depth):
        step = [j for j in figure["joints"] if j["parent"] in frontier]
        joints += step
        frontier = {j["child"] for j in step}
        keep |= frontier
    cut = copy.deepcopy(figure)
    cut["segments"] = [s for s in figure["segments"] if s["name"] in keep]
    cut["joints"] = joints
    cut["sites"] = [s for s in figure["sites"] if s["segment"] in keep]
    cut["groups"] = {}
    if cut.get("default_root_site") not in {s["name"] for s in cut["sites"]}:
        cut["default_root_site"] = ""
    cut["name"] = f"{figure['name']}_depth{depth}"
    return cut


def figure_seeds(source, out, stance_figure):
    out.mkdir(parents=True, exist_ok=True)
    figures = [json.loads(p.read_text()) for p in sorted((source / "server" / "figures").glob("*.json"))]
    if stance_figure:
        for args in (["--sex", "female", "--stature", "1.62", "--mass", "58"],
                     ["--stature", "1.0", "--mass", "25"], ["--stature", "2.3", "--mass", "250"]):
            text = subprocess.run([stance_figure, *args], check=True, capture_output=True,
                                  text=True).stdout
            figures.append(json.loads(text))
    count = 0
    for figure in figures:
        write_seed(out, json.dumps(figure, indent=2) + "\n")  # as the files are written
        write_seed(out, compact(figure))
        count += 2
    human = figures[0]
    for depth in (0, 1, 2, 3):
        write_seed(out, compact(cut_figure(human, depth)))
        count += 1
    minimal = {"format": "stance.figure", "version": 1, "name": "one", "root_segment": "body",
               "root_position": [0, 1, 0], "segments": [{"name": "body", "mass": 1, "com": [0, 0, 0]}],
               "joints": []}
    write_seed(out, compact(minimal))
    count += 1
    # Regressions: finite values whose sums overflowed forward kinematics or the centre of mass
    # before build_model bounded lengths and masses (found with figure_fuzz's checks).
    two = copy.deepcopy(minimal)
    two["segments"].append({"name": "arm", "mass": 1, "com": [0, 0, 0]})
    two["joints"] = [{"name": "shoulder", "parent": "body", "child": "arm",
                      "position": [0, 0, 0], "dofs": []}]
    far = copy.deepcopy(two)
    far["root_position"] = [1e308, 0, 0]
    far["joints"][0]["position"] = [1e308, 0, 0]
    heavy = copy.deepcopy(two)
    for segment in heavy["segments"]:
        segment["mass"], segment["com"] = 1e308, [1, 0, 0]
    sliding = copy.deepcopy(two)
    sliding["root_position"] = [1e308, 0, 0]
    sliding["joints"][0]["dofs"] = [{"name": "slide", "kind": "translation", "axis": [1, 0, 0],
                                     "lower": 0, "upper": 1e308, "rest": 1e308}]
    for figure in (two, far, heavy, sliding):
        write_seed(out, compact(figure))
        count += 1
    return count, human


def figure_tokens(human):
    tokens = {"stance.figure", "rotation", "translation"}

    def walk(node):
        if isinstance(node, dict):
            for key, value in node.items():
                tokens.add(key)
                walk(value)
        elif isinstance(node, list):
            for value in node:
                walk(value)

    walk({k: v for k, v in human.items() if k not in ("groups", "metadata")})
    tokens.update(s["name"] for s in human["segments"][:5])
    return tokens


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--source", required=True, type=pathlib.Path)
    parser.add_argument("--out", required=True, type=pathlib.Path)
    parser.add_argument("--stance-figure")
    args = parser.parse_args()
    for sub in ("protocol", "figure"):
        shutil.rmtree(args.out / sub, ignore_errors=True)
    n_protocol = protocol_seeds(args.source, args.out / "protocol")
    n_figure, human = figure_seeds(args.source, args.out / "figure", args.stance_figure)
    write_dict(args.out / "protocol.dict", schema_tokens(args.source))
    write_dict(args.out / "figure.dict", figure_tokens(human))
    print(f"make_corpus: {n_protocol} protocol seeds, {n_figure} figure seeds in {args.out}")


if __name__ == "__main__":
    main()
