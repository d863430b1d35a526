#include "export/bvh.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "common/check.hpp"
#include "kinematics/forward_kinematics.hpp"
#include "kinematics/reroot.hpp"
#include "support/bvh_reader.hpp"
#include "support/human.hpp"
#include "support/test_figures.hpp"

namespace stance {
namespace {

using testing::Bvh;
using testing::BvhPose;
using testing::BvhPositionMode;
using testing::parse_bvh;
using testing::pose_bvh;

constexpr double kDeg = 180.0 / M_PI;

/// BVH node name of segment s: the root segment's name, else the name of the joint leading to it.
std::string node_name(const Model& model, int s) {
  return s == model.root_segment ? model.segment_names[s]
                                 : model.joint_names[model.segment_joint[s]];
}

/// A yaw about +Y.
Mat3 yaw(double angle) { return Eigen::AngleAxisd(angle, Vec3::UnitY()).toRotationMatrix(); }

/// Random human postures within the limits: rooted at the left foot, at the right foot (re-rooted
/// in place), at the right foot moved and turned, and at the pelvis.
std::vector<Data> human_frames(const Model& model, std::uint32_t seed, int per_rooting) {
  std::mt19937 rng(seed);
  std::vector<Data> frames;
  const int left = model.site_id("left_ball");
  const int right = model.site_id("right_ball");
  for (int f = 0; f < 4 * per_rooting; ++f) {
    Data data(model);
    data.q = testing::random_posture(model, rng);
    set_root(model, data, left, data.X_W_root);
    const int rooting = f / per_rooting;
    if (rooting == 1) reroot(model, data, right);
    if (rooting == 2) {
      reroot(model, data, right);
      Pose moved = data.X_W_root;
      moved.R = yaw(0.7 + 0.1 * f) * moved.R;
      moved.p += Vec3(0.4, 0.05 * f, -1.3);
      set_root(model, data, right, moved);
    }
    if (rooting == 3) reroot(model, data, -1);
    frames.push_back(data);
  }
  return frames;
}

/// Largest distance between the reader's joint centres / End Sites and the model's FK, m.
struct FkMismatch {
  double position = 0.0;  ///< joint centres, root origin and End Sites, m
  double rotation = 0.0;  ///< Frobenius norm of the node-rotation difference
};

FkMismatch human_mismatch(const Model& model, const Bvh& bvh, std::span<const Data> frames,
                          double metres_per_unit = 1.0) {
  FkMismatch worst;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const Data& data = frames[f];
    const BvhPose pose = pose_bvh(bvh, static_cast<int>(f));
    auto position = [&](int node) { return Vec3(metres_per_unit * pose.p[node]); };
    const int root = bvh.node(model.segment_names[model.root_segment]);
    worst.position =
        std::max(worst.position, (position(root) - data.X_WS[model.root_segment].p).norm());
    worst.rotation =
        std::max(worst.rotation, (pose.R[root] - data.X_WS[model.root_segment].R).norm());
    for (int j = 0; j < model.njoints(); ++j) {
      const int node = bvh.node(model.joint_names[j]);
      worst.position = std::max(worst.position, (position(node) - data.p_WJ[j]).norm());
      worst.rotation =
          std::max(worst.rotation, (pose.R[node] - data.X_WS[model.joint_child[j]].R).norm());
    }
    for (const char* end :
         {"head_vertex", "left_fingertip", "right_fingertip", "left_toe_tip", "right_toe_tip"}) {
      const int site = model.site_id(end);
      const int node = bvh.end_site_of(node_name(model, model.site_segment[site]));
      worst.position =
          std::max(worst.position, (position(node) - site_pose(model, data, site).p).norm());
    }
  }
  return worst;
}

/// Values of node `name`'s channels at frame f.
std::vector<double> channels_at(const Bvh& bvh, const std::string& name, int f) {
  const testing::BvhNode& node = bvh.nodes[bvh.node(name)];
  const auto begin = bvh.motion[f].begin() + node.first_channel;
  return {begin, begin + static_cast<long>(node.channels.size())};
}

TEST(Bvh, HierarchyIsTheModelsJointTreeWithDocumentedChannels) {
  const Model model = testing::human_model();
  const std::vector<Data> frames = human_frames(model, 1, 1);
  BvhOptions options;
  options.fps = 24.0;
  const Bvh bvh = parse_bvh(bvh_string(model, frames, options));

  // ROOT pelvis + one JOINT per model joint, each once; an End Site on each leaf segment.
  int joints = 0, end_sites = 0;
  std::set<std::string> names;
  for (const testing::BvhNode& node : bvh.nodes) {
    if (node.end_site) {
      ++end_sites;
    } else {
      ++joints;
      names.insert(node.name);
    }
  }
  EXPECT_EQ(joints, model.njoints() + 1);
  EXPECT_EQ(joints, 37);
  EXPECT_EQ(names.size(), 37u);
  EXPECT_EQ(end_sites, 5);
  EXPECT_EQ(bvh.nodes[0].name, "pelvis");
  for (const char* leaf :
       {"atlanto_occipital", "wrist_left", "wrist_right", "toes_left", "toes_right"}) {
    EXPECT_NO_THROW(bvh.end_site_of(leaf)) << leaf;
  }
  // Each joint hangs under the node of its parent segment.
  for (int j = 0; j < model.njoints(); ++j) {
    const testing::BvhNode& node = bvh.nodes[bvh.node(model.joint_names[j])];
    ASSERT_GE(node.parent, 0);
    EXPECT_EQ(bvh.nodes[node.parent].name, node_name(model, model.joint_parent[j]))
        << model.joint_names[j];
  }
  // Channels: 6 at the root (positions first), 3 rotations in the documented order elsewhere.
  const std::vector<std::string> rotations{"Xrotation", "Zrotation", "Yrotation"};
  std::vector<std::string> root_channels{"Xposition", "Yposition", "Zposition"};
  root_channels.insert(root_channels.end(), rotations.begin(), rotations.end());
  EXPECT_EQ(bvh.nodes[0].channels, root_channels);
  for (std::size_t n = 1; n < bvh.nodes.size(); ++n) {
    if (!bvh.nodes[n].end_site) {
      EXPECT_EQ(bvh.nodes[n].channels, rotations) << bvh.nodes[n].name;
    }
  }
  EXPECT_EQ(std::string(bvh_rotation_channels(BvhRotationOrder::kXZY)),
            "Xrotation Zrotation Yrotation");
  EXPECT_EQ(bvh.channel_count, 6 + 3 * model.njoints());
  EXPECT_EQ(bvh.frames, static_cast<int>(frames.size()));
  EXPECT_EQ(bvh.motion.size(), frames.size());
  EXPECT_NEAR(bvh.frame_time, 1.0 / 24.0, 1e-15);
  // The rest-posture offsets are the joint offsets (the human's frames are world-aligned).
  EXPECT_TRUE(bvh.nodes[0].offset.isZero());
  const int knee = model.joint_id("knee_left");
  EXPECT_LE((bvh.nodes[bvh.node("knee_left")].offset - model.X_PJ[knee].p).norm(), 1e-9);
}

TEST(Bvh, JointCentresMatchForwardKinematicsAtEveryFrameUnderAnyRooting) {
  const Model model = testing::human_model();
  const std::vector<Data> frames = human_frames(model, 2, 6);
  const Bvh bvh = parse_bvh(bvh_string(model, frames));
  ASSERT_EQ(bvh.frames, 24);
  const FkMismatch mismatch = human_mismatch(model, bvh, frames);
  EXPECT_LT(mismatch.position, 1e-3);  // the requirement: 1 mm
  EXPECT_LT(mismatch.position, 1e-8);  // what 9 decimals give
  EXPECT_LT(mismatch.rotation, 1e-9);
  // The frames really differ in rooting and placement: the right foot moved 1.3 m back.
  EXPECT_GT((frames[12].X_WS[model.root_segment].p - frames[0].X_WS[model.root_segment].p).norm(),
            0.5);
}

TEST(Bvh, ReRootingWithoutMotionLeavesTheChannelsUnchanged) {
  const Model model = testing::human_model();
  std::mt19937 rng(4);
  std::vector<Data> frames(3, Data(model));
  frames[0].q = testing::random_posture(model, rng);
  forward_kinematics(model, frames[0]);
  frames[1] = frames[0];
  reroot(model, frames[1], model.site_id("right_ball"));
  frames[2] = frames[0];
  reroot(model, frames[2], model.site_id("head_vertex"));
  const Bvh bvh = parse_bvh(bvh_string(model, frames));
  for (int f = 1; f < 3; ++f) {
    for (int c = 0; c < bvh.channel_count; ++c) {
      EXPECT_NEAR(bvh.motion[f][c], bvh.motion[0][c], 1e-8) << "frame " << f << " channel " << c;
    }
  }
}

TEST(Bvh, ExportsTheRecordedPostureNotStaleCaches) {
  const Model model = testing::human_model();
  std::mt19937 rng(5);
  Data stale(model);
  stale.q = testing::random_posture(model, rng);  // FK not rerun: X_WS is still the rest pose
  Data fresh = stale;
  forward_kinematics(model, fresh);
  const Bvh bvh = parse_bvh(bvh_string(model, std::span(&stale, 1)));
  EXPECT_LT(human_mismatch(model, bvh, std::span(&fresh, 1)).position, 1e-8);
}

TEST(Bvh, RandomFiguresWithRotatedJointFramesAndTranslationsMatchFk) {
  // Random trees: random root orientation, rotated joint frames, general axes, translation DOFs.
  std::mt19937 rng(6);
  for (std::uint32_t seed = 1; seed <= 6; ++seed) {
    const Model model = build_model(testing::make_random_figure(seed));
    Data rest(model);
    set_root(model, rest, -1, model.X_W_root_rest);
    std::vector<Data> frames;
    for (int f = 0; f < 6; ++f) {
      Data data(model);
      data.q = testing::random_posture(model, rng);
      set_root(model, data, f % model.nsites(), data.X_W_root);
      frames.push_back(data);
    }
    const std::string text = bvh_string(model, frames);
    const Bvh bvh = parse_bvh(text);
    bool has_position_joint = false;
    for (std::size_t n = 1; n < bvh.nodes.size(); ++n) {
      has_position_joint = has_position_joint || bvh.nodes[n].channels.size() == 6;
    }
    double worst_p = 0.0, worst_R = 0.0;
    for (int f = 0; f < 6; ++f) {
      // Blender replaces OFFSET by position channels, others add them: the file reads the same.
      for (const BvhPositionMode mode :
           {BvhPositionMode::kAddToOffset, BvhPositionMode::kReplaceOffset}) {
        const BvhPose pose = pose_bvh(bvh, f, mode);
        for (int s = 0; s < model.nsegments(); ++s) {
          const int node = bvh.node(node_name(model, s));
          worst_p = std::max(worst_p, (pose.p[node] - frames[f].X_WS[s].p).norm());
          // A node frame is its segment frame turned by the segment's rest world rotation.
          const Mat3 R_W_node = frames[f].X_WS[s].R * rest.X_WS[s].R.transpose();
          worst_R = std::max(worst_R, (pose.R[node] - R_W_node).norm());
        }
      }
    }
    EXPECT_LT(worst_p, 1e-8) << "seed " << seed;
    EXPECT_LT(worst_R, 1e-8) << "seed " << seed;
    if (seed == 1) {
      EXPECT_TRUE(has_position_joint) << "figure 1 has translation DOFs";
    }
    // At all-zero channels the BVH skeleton is the rest posture (root at the origin), except
    // below a translation joint, whose OFFSET is 0 (its position channels carry its offset).
    const BvhPose zero = pose_bvh(bvh, -1);
    const Vec3 p_root = rest.X_WS[model.root_segment].p;
    auto translates = [&](int s) {
      return bvh.nodes[bvh.node(node_name(model, s))].channels.size() == 6;
    };
    for (int s = 0; s < model.nsegments(); ++s) {
      bool below_translation = false;
      for (int up = s; up != model.root_segment; up = model.joint_parent[model.segment_joint[up]]) {
        below_translation = below_translation || translates(up);
      }
      if (below_translation) continue;
      EXPECT_LE((zero.p[bvh.node(node_name(model, s))] - (rest.X_WS[s].p - p_root)).norm(), 1e-8)
          << "seed " << seed << " segment " << s;
    }
  }
}

TEST(Bvh, RestPostureStandsUprightFacingPlusZAndBlendersFront) {
  const Model model = testing::human_model();
  const Data rest(model);
  const Bvh bvh = parse_bvh(bvh_string(model, std::span(&rest, 1)));
  // The rest posture writes zero rotations: Blender's rest armature is the standing figure.
  for (std::size_t n = 0; n < bvh.nodes.size(); ++n) {
    const testing::BvhNode& node = bvh.nodes[n];
    for (std::size_t c = 0; c < node.channels.size(); ++c) {
      if (node.channels[c].find("rotation") != std::string::npos) {
        EXPECT_EQ(bvh.motion[0][node.first_channel + c], 0.0) << node.name;
      }
    }
  }
  for (const int f : {-1, 0}) {  // the rest skeleton (offsets only) and the frame
    const BvhPose pose = pose_bvh(bvh, f);
    auto at = [&](const std::string& name) { return pose.p[bvh.node(name)]; };
    const Vec3 head_top = pose.p[bvh.end_site_of("atlanto_occipital")];
    const Vec3 toe_tip = pose.p[bvh.end_site_of("toes_left")];
    // Upright along +Y: head above neck above pelvis above knees above ankles.
    EXPECT_GT(head_top.y(), at("atlanto_occipital").y());
    EXPECT_GT(at("atlanto_occipital").y(), at("v18").y());
    EXPECT_GT(at("v18").y(), at("pelvis").y() + 0.4);
    EXPECT_GT(at("pelvis").y(), at("knee_left").y() + 0.3);
    EXPECT_GT(at("knee_left").y(), at("ankle_left").y() + 0.3);
    EXPECT_NEAR(head_top.y() - toe_tip.y(), 1.75 - 0.02, 0.03);  // stature, toe tip 2 cm up
    // Facing +Z: the toes point forward; the figure's left is +X.
    EXPECT_GT(toe_tip.z(), at("ankle_left").z() + 0.15);
    EXPECT_GT(at("hip_left").x(), 0.05);
    EXPECT_LT(at("hip_right").x(), -0.05);
    // Blender's importer at its defaults (Forward -Z, Up Y) maps BVH (x, y, z) to (x, -z, y):
    // upright along Blender +Z, facing Blender -Y (its front view), left on +X.
    Mat3 bvh_to_blender;
    bvh_to_blender << 1, 0, 0, 0, 0, -1, 0, 1, 0;
    const Vec3 head_b = bvh_to_blender * head_top, toe_b = bvh_to_blender * toe_tip;
    const Vec3 ankle_b = bvh_to_blender * at("ankle_left");
    EXPECT_GT(head_b.z(), toe_b.z() + 1.6);
    EXPECT_LT(toe_b.y(), ankle_b.y() - 0.15);
    EXPECT_GT((bvh_to_blender * at("hip_left")).x(), 0.05);
  }
  // Frame 0 stands on the floor where the figure stands: the root is the pelvis's rest position.
  const std::vector<double> root = channels_at(bvh, "pelvis", 0);
  EXPECT_NEAR(root[1], model.X_W_root_rest.p.y(), 1e-9);
  EXPECT_NEAR(pose_bvh(bvh, 0).p[bvh.end_site_of("toes_left")].y(), 0.0, 0.05);
}

TEST(Bvh, DefaultOrderWritesHipAndKneeDofAnglesThemselves) {
  const Model model = testing::human_model();
  std::mt19937 rng(7);
  Data data(model);
  data.q = testing::random_posture(model, rng);
  forward_kinematics(model, data);
  const Bvh bvh = parse_bvh(bvh_string(model, std::span(&data, 1)));
  for (const char* side : {"left", "right"}) {
    const std::string hip = std::string("hip_") + side;
    const std::vector<double> angles = channels_at(bvh, hip, 0);  // X, Z, Y
    const int k = model.dof_begin[model.joint_id(hip)];
    // hip DOF axes: flexion -X, abduction +-Z, internal rotation -+Y.
    for (int c = 0; c < 3; ++c) {
      const Vec3& axis = model.dof_axis[k + c];
      EXPECT_NEAR(angles[c], axis.sum() * kDeg * data.q[k + c], 1e-6) << hip << " channel " << c;
    }
    const std::string knee = std::string("knee_") + side;
    const std::vector<double> knee_angles = channels_at(bvh, knee, 0);
    EXPECT_NEAR(knee_angles[0], kDeg * data.q[model.dof_begin[model.joint_id(knee)]], 1e-6);
    EXPECT_NEAR(knee_angles[1], 0.0, 1e-6);
    EXPECT_NEAR(knee_angles[2], 0.0, 1e-6);
  }
}

TEST(Bvh, CurvesStayContinuousThroughGimbalLockAndPast180Degrees) {
  const Model model = testing::human_model();
  const int flexion = model.dof_id("shoulder_left.flexion");
  const int abduction = model.dof_id("shoulder_left.abduction");
  const int rotation = model.dof_id("shoulder_left.internal_rotation");
  std::vector<Data> frames;
  // Abduct the left arm from 0 to 178 deg (through the X Z Y lock at 90 deg, hit exactly) while
  // flexing the right shoulder past 90 deg and back; 1 deg steps.
  for (int f = 0; f <= 178; ++f) {
    Data data(model);
    data.q[flexion] = 0.3;
    data.q[abduction] = f * M_PI / 180.0;
    data.q[rotation] = 0.2;
    data.q[model.dof_id("shoulder_right.flexion")] = 2.5 * std::sin(f * M_PI / 178.0);
    data.q[model.dof_id("shoulder_right.abduction")] = 0.4;
    forward_kinematics(model, data);
    frames.push_back(data);
  }
  const Bvh bvh = parse_bvh(bvh_string(model, frames));
  double worst_step = 0.0;
  for (int f = 0; f < bvh.frames; ++f) {
    if (f > 0) {
      for (int c = 0; c < bvh.channel_count; ++c) {
        worst_step = std::max(worst_step, std::fabs(bvh.motion[f][c] - bvh.motion[f - 1][c]));
      }
    }
    // The left shoulder's channels are its DOF angles (axes -X, +Z, -Y), past 90 deg as well.
    const std::vector<double> angles = channels_at(bvh, "shoulder_left", f);
    // Through the lock too (frame 90), where the last angle is kept from the frame before.
    EXPECT_NEAR(angles[0], -0.3 * kDeg, 1e-5) << "frame " << f;
    EXPECT_NEAR(angles[1], f, 1e-5) << "frame " << f;
    EXPECT_NEAR(angles[2], -0.2 * kDeg, 1e-5) << "frame " << f;
  }
  EXPECT_LT(worst_step, 3.0);  // degrees per frame: no flip anywhere
  EXPECT_LT(human_mismatch(model, bvh, frames).position, 1e-8);
}

TEST(Bvh, EveryRotationOrderReproducesFk) {
  const Model model = testing::human_model();
  const std::vector<Data> frames = human_frames(model, 8, 2);
  for (const BvhRotationOrder order :
       {BvhRotationOrder::kXYZ, BvhRotationOrder::kXZY, BvhRotationOrder::kYXZ,
        BvhRotationOrder::kYZX, BvhRotationOrder::kZXY, BvhRotationOrder::kZYX}) {
    BvhOptions options;
    options.rotation_order = order;
    const Bvh bvh = parse_bvh(bvh_string(model, frames, options));
    std::string listed;
    for (int c = 3; c < 6; ++c) listed += (c > 3 ? " " : "") + bvh.nodes[0].channels[c];
    EXPECT_EQ(listed, bvh_rotation_channels(order));
    const FkMismatch mismatch = human_mismatch(model, bvh, frames);
    EXPECT_LT(mismatch.position, 1e-8) << listed;
    EXPECT_LT(mismatch.rotation, 1e-9) << listed;
  }
}

TEST(Bvh, CentimetresScaleLengthsNotAngles) {
  const Model model = testing::human_model();
  const std::vector<Data> frames = human_frames(model, 9, 1);
  BvhOptions cm;
  cm.units = BvhUnits::kCentimetres;
  const Bvh in_m = parse_bvh(bvh_string(model, frames));
  const Bvh in_cm = parse_bvh(bvh_string(model, frames, cm));
  for (std::size_t n = 0; n < in_m.nodes.size(); ++n) {
    EXPECT_LE((in_cm.nodes[n].offset - 100.0 * in_m.nodes[n].offset).norm(), 1e-6);
  }
  for (int f = 0; f < in_m.frames; ++f) {
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(in_cm.motion[f][c], 100.0 * in_m.motion[f][c], 1e-6);
    for (int c = 3; c < in_m.channel_count; ++c) {
      EXPECT_NEAR(in_cm.motion[f][c], in_m.motion[f][c], 1e-9);
    }
  }
  EXPECT_LT(human_mismatch(model, in_cm, frames, 0.01).position, 1e-8);
}

TEST(Bvh, DecimalsSetThePrecision) {
  const Model model = testing::human_model();
  const std::vector<Data> frames = human_frames(model, 10, 1);
  BvhOptions coarse;
  coarse.decimals = 4;
  const std::string text = bvh_string(model, frames, coarse);
  const Bvh bvh = parse_bvh(text);
  // Every number of a MOTION line has exactly 4 decimals.
  std::istringstream lines(text.substr(text.find("Frame Time:")));
  std::string line;
  std::getline(lines, line);
  std::getline(lines, line);
  std::istringstream values(line);
  std::string value;
  int count = 0;
  while (values >> value) {
    ++count;
    EXPECT_EQ(value.size() - value.find('.'), 5u) << value;
  }
  EXPECT_EQ(count, bvh.channel_count);
  // 1e-4 deg per joint over ~25 joints down a limb: still within the 1 mm requirement, but
  // coarser than the default.
  const double error = human_mismatch(model, bvh, frames).position;
  EXPECT_LT(error, 1e-3);
  EXPECT_GT(error, 1e-6);
}

/// Expects write_bvh to throw FieldError naming `field`, writing nothing.
void expect_rejected(const Model& model, std::span<const Data> frames, const BvhOptions& options,
                     const std::string& field) {
  std::ostringstream out;
  try {
    write_bvh(model, frames, options, out);
    ADD_FAILURE() << "accepted; expected an error on " << field;
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), field) << e.what();
  }
  EXPECT_TRUE(out.str().empty()) << field;
}

TEST(Bvh, RejectsBadOptionsAndPosturesWritingNothing) {
  const Model model = testing::human_model();
  const std::vector<Data> good(2, Data(model));
  for (const double fps : {0.0, -30.0, std::numeric_limits<double>::quiet_NaN(),
                           std::numeric_limits<double>::infinity()}) {
    BvhOptions options;
    options.fps = fps;
    expect_rejected(model, good, options, "fps");
  }
  for (const int decimals : {0, 16}) {
    BvhOptions options;
    options.decimals = decimals;
    expect_rejected(model, good, options, "decimals");
  }
  expect_rejected(model, {}, {}, "frames");

  std::vector<Data> frames = good;
  frames[1].q.resize(5);
  expect_rejected(model, frames, {}, "frames[1].q");
  frames = good;
  frames[0].q[3] = std::numeric_limits<double>::quiet_NaN();
  expect_rejected(model, frames, {}, "frames[0].q");
  frames = good;
  frames[1].root_site = model.nsites();
  expect_rejected(model, frames, {}, "frames[1].root_site");
  frames = good;
  frames[0].X_W_root.R *= 2.0;
  expect_rejected(model, frames, {}, "frames[0].X_W_root");
  frames = good;
  frames[0].X_W_root.p.x() = std::numeric_limits<double>::infinity();
  expect_rejected(model, frames, {}, "frames[0].X_W_root");

  const Model other = build_model(testing::make_random_figure(3));
  const std::vector<Data> foreign{Data(model), Data(other)};
  expect_rejected(model, foreign, {}, "frames[1]");

  FigureSpec spec = testing::make_random_figure(2);
  spec.joints[3].name = "j 3";
  const Model spaced = build_model(spec);
  const std::vector<Data> spaced_frames{Data(spaced)};
  expect_rejected(spaced, spaced_frames, {},
                  "joints[" + std::to_string(spaced.joint_id("j 3")) + "].name");
}

}  // namespace
}  // namespace stance
