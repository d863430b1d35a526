#pragma once
/// BVH export: writes a sequence of postures of one Model (a played timeline, or any range of it,
/// already sampled at the chosen frame rate; a time range is a subspan of those frames) as a
/// Biovision Hierarchy file that Blender, Maya, MotionBuilder and most motion tools import. Reads
/// the Model and the postures; changes neither.
///
/// HIERARCHY. The BVH tree is the model's canonical joint tree, whatever site roots each posture:
///  - `ROOT <root segment>` (the pelvis), `OFFSET 0 0 0`, 6 channels: `Xposition Yposition
///    Zposition` (the root segment's origin in world) then the 3 rotation channels;
///  - one `JOINT <joint name>` per model joint, nested under the node of its parent segment in
///    joint-id order; 3 rotation channels each (also for joints with 1 or 2 DOFs, or none: the
///    rotation is decomposed from the joint's whole rotation, so any DOF axes are handled). A
///    joint with translation DOFs gets `Xposition Yposition Zposition` first (6 channels) and
///    `OFFSET 0 0 0`: its position channels are its whole offset from the parent joint, which
///    readers that add OFFSET to the channels and readers that replace OFFSET by them (Blender)
///    both read the same. Every other joint's OFFSET is its joint centre relative to the parent
///    segment's origin (the parent joint centre) in the parent node's axes, in the rest posture;
///  - one `End Site` per leaf segment (head, hands, toes of the human figure): the segment's site
///    whose name ends in `tip` or `vertex` (toe tip, fingertip, head vertex), else its site
///    farthest from the segment origin (its joint centre), else its centre of mass.
///
/// Joint frames. A BVH node's frame has the origin of its model segment and is parallel to the
/// world when the figure stands in the rest posture (q = the model's rest values, the root segment
/// at the model's rest placement): node frame = segment frame turned by R_WS,rest^T. So at all-zero
/// channels the BVH skeleton is the rest posture, and joints whose frame is rotated in its parent
/// segment (JointSpec::orientation) or segments whose rest frame is not world-aligned are handled.
/// The human figure's segment frames are world-aligned at rest, so there a node's frame is its
/// segment's frame. A node's rotation is computed from the segments' world poses (Data::X_WS after
/// forward kinematics) as R_parent^T R_child, so re-rooting (at either foot or anywhere) does not
/// change the file.
///
/// Rotations. Each node's rotation is written as 3 Euler angles in degrees in one order for all
/// nodes (BvhOptions::rotation_order), listed as the channels are: for `Xrotation Zrotation
/// Yrotation` the node's rotation in its parent node is R = Rx(x) Rz(z) Ry(y) (intrinsic: each
/// turn about the axis as already turned by the ones before; the usual BVH reading, and Blender's:
/// its importer composes the channels in their listed order). The default, X Z Y, is the human
/// figure's own DOF order for the spine, neck, shoulders, hips, ankles (flexion about X, lateral
/// bend or abduction about Z, axial rotation about Y), so those channels are the DOF angles
/// themselves (up to the sign of the DOF axis; the wrists differ) and the order's gimbal lock
/// (middle angle +-90 deg) only meets a shoulder abducted to exactly 90 deg (the wrists stay below
/// 81 deg). Across frames each node takes, of the two Euler triples of its rotation, the one
/// nearest the previous frame's, with angles unwrapped past +-180 deg (so they may leave that
/// range), and at the lock keeps its last angle from the previous frame: the curves have no flips
/// and a shoulder abducting past 90 deg reads 91, 92... as its DOF does.
///
/// Axes and units. BVH axes are Stance's world axes: +Y up, +Z forward (the figure faces +Z), +X
/// the figure's left; right-handed. Y-up with the character facing +Z is the common BVH convention,
/// and exactly what Blender's BVH importer assumes by default (Forward -Z, Up Y): it maps BVH +Y to
/// Blender +Z (up) and BVH -Z to Blender +Y, so the figure imports upright, facing Blender's -Y,
/// i.e. towards the viewer of the Front view (Blender's "front"), its left on +X. Import with the
/// importer's defaults (Forward -Z, Up Y, Rotation "Euler (Native)"); no axis change is needed.
/// Lengths are metres by default: Blender's units are metres, so import with Scale 1.0; with
/// kCentimetres (what some tools expect) import into Blender with Scale 0.01. Angles are degrees
/// (BVH's unit). tests/blender imports an exported step and turn into Blender 3.4 (Debian's) both
/// ways and checks every bone's head against the solver's joints (within 1 mm; measured 0.001 mm).
/// Debian's Blender 3.4 runs on Python 3.11, whose open() refuses the "rU" mode its BVH importer
/// uses: there it fails on every file until the importer is patched (see that test).
///
/// MOTION. `Frames: <n>`, `Frame Time: <1/fps>` s, then one line per posture: the channel values
/// in HIERARCHY order. Blender maps each BVH frame to one scene frame from its Start Frame; tick
/// its "Update Scene FPS" to play at the exported rate.
///
/// Precision. Numbers carry BvhOptions::decimals digits after the point. Measured on random human
/// postures, joint centres recomputed from the file match forward kinematics to 3e-9 m with the
/// default 9 decimals, 2e-6 m with 6, 2e-4 m with 4 (the rounding of the angles dominates, added
/// up over the ~22 joints from the root to a fingertip); fewer than 4 can miss 1 mm. Numbers are
/// written locale-independently ("." as the decimal point); a value that rounds to zero is written
/// "0.0...".

#include <ostream>
#include <span>
#include <string>

#include "kinematics/data.hpp"
#include "kinematics/model.hpp"

namespace stance {

/// Length unit of OFFSETs and position channels.
enum class BvhUnits {
  kMetres,       ///< m (Blender import Scale 1.0)
  kCentimetres,  ///< cm (Blender import Scale 0.01)
};

/// Order of the 3 rotation channels of every node, as listed; R = R_first R_second R_third.
enum class BvhRotationOrder { kXYZ, kXZY, kYXZ, kYZX, kZXY, kZYX };

/// What to write.
struct BvhOptions {
  double fps = 30.0;                                         ///< frames per second, finite, > 0
  BvhUnits units = BvhUnits::kMetres;                        ///< unit of lengths
  BvhRotationOrder rotation_order = BvhRotationOrder::kXZY;  ///< Euler order of every node
  int decimals = 9;  ///< digits after the decimal point of every number, in [1, 15]
};

/// Writes `frames` (one posture each, in play order, 1/fps apart) as BVH text to `out`. Each
/// frame's posture is its q and its rooting (root_site, X_W_root); forward kinematics is redone
/// from them, so stale caches in a Data do not matter and the frames may be rooted differently.
/// Validates everything before writing anything: throws FieldError `fps` (not finite or <= 0),
/// `decimals` (outside [1, 15]), `units` / `rotation_order` (not an enumerator), `frames` (empty),
/// `frames[i]` (a Data built for another model), `frames[i].q` (wrong size or not finite),
/// `frames[i].root_site` (no such site), `frames[i].X_W_root` (not finite or not a rotation),
/// `joints[j].name` / `segments[s].name` (a name BVH cannot carry: empty, or with whitespace or
/// braces). Write failures show in `out`'s state.
void write_bvh(const Model& model, std::span<const Data> frames, const BvhOptions& options,
               std::ostream& out);

/// write_bvh into a string.
std::string bvh_string(const Model& model, std::span<const Data> frames,
                       const BvhOptions& options = {});

/// The rotation channel names of `order` as written, e.g. "Xrotation Zrotation Yrotation".
const char* bvh_rotation_channels(BvhRotationOrder order);

}  // namespace stance
