"""Runs inside Blender: blender -b --factory-startup --python read_in_blender.py -- BVH OUT [SCALE]

Imports BVH with Blender's own BVH importer at its defaults (only the file path is given, and
SCALE when it is: Forward -Z, Up Y, Scale 1.0, frames from the scene's start frame) and writes to OUT, as JSON,
what Blender made of it: the armature's bones with their parents, and every bone's head (its
joint centre) in Blender world coordinates at every imported frame.
"""
import json
import sys

import bpy

args = sys.argv[sys.argv.index("--") + 1:]
bvh_path, out_path = args[0], args[1]
options = {"global_scale": float(args[2])} if len(args) > 2 else {}

bpy.ops.wm.read_factory_settings(use_empty=True)

# Debian's Blender 3.4 runs on Debian's Python 3.11, which removed open()'s "U" mode; the BVH
# importer still opens its file with "rU" and fails on every file. "U" (universal newlines) has
# been what "r" does since Python 3.0, so the importer gets an open() that drops it: the import
# itself is Blender's, unchanged.
import builtins  # noqa: E402

from io_anim_bvh import import_bvh  # noqa: E402


def _open(file, mode="r", *args, **kwargs):
    return builtins.open(file, mode.replace("U", ""), *args, **kwargs)


import_bvh.open = _open

result = bpy.ops.import_anim.bvh(filepath=bvh_path, **options)
armatures = [o for o in bpy.context.scene.objects if o.type == "ARMATURE"]
report = {"import": sorted(result), "armatures": len(armatures), "frames": []}
if armatures:
    armature = armatures[0]
    scene = bpy.context.scene
    action = armature.animation_data.action if armature.animation_data else None
    first, last = (int(round(v)) for v in action.frame_range) if action else (1, 1)
    report["bones"] = {b.name: (b.parent.name if b.parent else None)
                       for b in armature.data.bones}
    report["frame_range"] = [first, last]
    for f in range(first, last + 1):
        scene.frame_set(f)
        world = armature.matrix_world
        report["frames"].append({pb.name: list(world @ pb.head) for pb in armature.pose.bones})

with open(out_path, "w") as out:
    json.dump(report, out)
