#include "export/bvh.hpp"

#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <numbers>
#include <sstream>
#include <vector>

#include "common/check.hpp"
#include "kinematics/forward_kinematics.hpp"
#include "kinematics/reroot.hpp"

namespace stance {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDegrees = 180.0 / kPi;

// The axes (0 = X, 1 = Y, 2 = Z) of an Euler order, first to last, and its parity: +1 when
// (i, j, k) is a cyclic permutation of (X, Y, Z), -1 otherwise.
struct EulerAxes {
  int i, j, k;
  double parity;
};

EulerAxes euler_axes(BvhRotationOrder order) {
  switch (order) {
    case BvhRotationOrder::kXYZ:
      return {0, 1, 2, 1.0};
    case BvhRotationOrder::kXZY:
      return {0, 2, 1, -1.0};
    case BvhRotationOrder::kYXZ:
      return {1, 0, 2, -1.0};
    case BvhRotationOrder::kYZX:
      return {1, 2, 0, 1.0};
    case BvhRotationOrder::kZXY:
      return {2, 0, 1, 1.0};
    case BvhRotationOrder::kZYX:
      return {2, 1, 0, -1.0};
  }
  throw FieldError("rotation_order", "unknown rotation order");
}

Mat3 axis_rotation(int axis, double angle) {
  return Eigen::AngleAxisd(angle, Vec3::Unit(axis)).toRotationMatrix();
}

// `angle` plus the multiple of 2 pi that brings it nearest `reference`.
double unwrap(double angle, double reference) {
  return angle + 2.0 * kPi * std::round((reference - angle) / (2.0 * kPi));
}

// Euler angles (a, b, c), rad, with R = R_i(a) R_j(b) R_k(c), of the two triples of R (and their
// 2 pi shifts) the one nearest `previous`. b comes from R's (i, k) entry, c from row i, and a is
// then fitted to R R_k(c)^T R_j(b)^T = R_i(a), which keeps the triple exact to rounding even near
// the gimbal lock |b| = 90 deg, where only a +- c is defined (c is kept from `previous` there).
Vec3 euler_angles(const Mat3& R, const EulerAxes& axes, const Vec3& previous) {
  const auto [i, j, k, s] = axes;
  const double cos_b = std::hypot(R(i, i), R(i, j));
  const double b = std::atan2(s * R(i, k), cos_b);
  const double c = cos_b > 1e-12 ? std::atan2(-s * R(i, j), R(i, i)) : previous[2];
  const Mat3 M = R * axis_rotation(k, -c) * axis_rotation(j, -b);
  const double a = std::atan2(s * M(k, j), M(j, j));
  // The other triple of the same rotation: R_i(a + pi) R_j(pi - b) R_k(c + pi).
  const Vec3 first(unwrap(a, previous[0]), unwrap(b, previous[1]), unwrap(c, previous[2]));
  const Vec3 second(unwrap(a + kPi, previous[0]), unwrap(kPi - b, previous[1]),
                    unwrap(c + kPi, previous[2]));
  return (first - previous).lpNorm<1>() <= (second - previous).lpNorm<1>() ? first : second;
}

// A name BVH can carry as one token.
bool valid_bvh_name(const std::string& name) {
  if (name.empty()) return false;
  for (const char ch : name) {
    if (std::isspace(static_cast<unsigned char>(ch)) || ch == '{' || ch == '}') return false;
  }
  return true;
}

// Whether `name` ends with `suffix`.
bool ends_with(const std::string& name, const std::string& suffix) {
  return name.size() >= suffix.size() &&
         name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The BVH layout of a model: the node tree, each node's rest rotation, offset and End Site.
struct Skeleton {
  std::vector<int> order;                  // segments in HIERARCHY order, the root segment first
  std::vector<std::vector<int>> kids;      // [nsegments] child segments in joint-id order
  std::vector<Mat3> R_WS_rest;             // [nsegments] segment rotations in the rest posture
  std::vector<std::uint8_t> has_position;  // [nsegments] writes position channels
  std::vector<Vec3> offset;                // [nsegments] OFFSET in the parent node's frame, m
  std::vector<Vec3> end_offset;            // [nsegments] End Site OFFSET in the node frame, m
};

Skeleton make_skeleton(const Model& model) {
  const int nseg = model.nsegments();
  Skeleton sk;
  sk.kids.resize(nseg);
  for (int j = 0; j < model.njoints(); ++j) {
    sk.kids[model.joint_parent[j]].push_back(model.joint_child[j]);
  }
  // Depth-first from the root segment: the order BVH nests nodes and lists channels.
  std::vector<int> stack{model.root_segment};
  while (!stack.empty()) {
    const int s = stack.back();
    stack.pop_back();
    sk.order.push_back(s);
    for (auto it = sk.kids[s].rbegin(); it != sk.kids[s].rend(); ++it) stack.push_back(*it);
  }
  STANCE_ASSERT(static_cast<int>(sk.order.size()) == nseg);
  // The rest posture standing at the model's rest placement gives each node's frame.
  Data rest(model);
  rest.q = Eigen::Map<const Eigen::VectorXd>(model.dof_rest.data(), model.ndofs());
  set_root(model, rest, -1, model.X_W_root_rest);
  sk.R_WS_rest.resize(nseg);
  for (int s = 0; s < nseg; ++s) sk.R_WS_rest[s] = rest.X_WS[s].R;
  // Offsets: a joint centre in its parent segment, turned into the parent node's frame.
  sk.has_position.assign(nseg, 0);
  sk.offset.assign(nseg, Vec3::Zero());
  sk.has_position[model.root_segment] = 1;
  for (int j = 0; j < model.njoints(); ++j) {
    const int child = model.joint_child[j];
    bool translates = false;
    for (int k = model.dof_begin[j]; k < model.dof_begin[j] + model.dof_count[j]; ++k) {
      translates = translates || model.dof_kind[k] == DofKind::kTranslation;
    }
    sk.has_position[child] = translates ? 1 : 0;
    if (!translates) sk.offset[child] = sk.R_WS_rest[model.joint_parent[j]] * model.X_PJ[j].p;
  }
  // End Sites of the leaves: a "...tip" or "...vertex" site, else the farthest site, else the CM.
  sk.end_offset.assign(nseg, Vec3::Zero());
  for (int s = 0; s < nseg; ++s) {
    if (!sk.kids[s].empty()) continue;
    int best = -1;
    bool best_named = false;
    double best_distance = -1.0;
    for (int site = 0; site < model.nsites(); ++site) {
      if (model.site_segment[site] != s) continue;
      const std::string& name = model.site_names[site];
      const bool named = ends_with(name, "tip") || ends_with(name, "vertex");
      const double distance = model.X_SSite[site].p.norm();
      if ((named && !best_named) || (named == best_named && distance > best_distance)) {
        best = site;
        best_named = named;
        best_distance = distance;
      }
    }
    const Vec3 p_S = best >= 0 ? model.X_SSite[best].p : model.segment_com[s];
    sk.end_offset[s] = sk.R_WS_rest[s] * p_S;
  }
  return sk;
}

void validate(const Model& model, std::span<const Data> frames, const BvhOptions& options) {
  if (!std::isfinite(options.fps) || options.fps <= 0.0) {
    throw FieldError("fps", "must be finite and > 0");
  }
  if (options.decimals < 1 || options.decimals > 15) {
    throw FieldError("decimals", "must be between 1 and 15");
  }
  euler_axes(options.rotation_order);
  if (options.units != BvhUnits::kMetres && options.units != BvhUnits::kCentimetres) {
    throw FieldError("units", "unknown unit");
  }
  if (frames.empty()) throw FieldError("frames", "no frames to export");
  // The root node carries the root segment's name, every other node its joint's.
  const int root = model.root_segment;
  if (!valid_bvh_name(model.segment_names[root])) {
    throw FieldError("segments[" + std::to_string(root) + "].name",
                     "'" + model.segment_names[root] +
                         "' cannot be a BVH name (empty, whitespace "
                         "or braces)");
  }
  for (int j = 0; j < model.njoints(); ++j) {
    if (!valid_bvh_name(model.joint_names[j])) {
      throw FieldError("joints[" + std::to_string(j) + "].name",
                       "'" + model.joint_names[j] +
                           "' cannot be a BVH name (empty, whitespace "
                           "or braces)");
    }
  }
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const Data& data = frames[f];
    const std::string field = "frames[" + std::to_string(f) + "]";
    if (static_cast<int>(data.X_WS.size()) != model.nsegments() ||
        static_cast<int>(data.joint_order.size()) != model.njoints()) {
      throw FieldError(field, "a posture of another model");
    }
    if (data.q.size() != model.ndofs()) {
      throw FieldError(field + ".q", "has " + std::to_string(data.q.size()) +
                                         " values, the model has " + std::to_string(model.ndofs()) +
                                         " DOFs");
    }
    if (!data.q.allFinite()) throw FieldError(field + ".q", "not finite");
    if (data.root_site < -1 || data.root_site >= model.nsites()) {
      throw FieldError(field + ".root_site", "unknown site id " + std::to_string(data.root_site));
    }
    const Pose& X = data.X_W_root;
    if (!X.R.allFinite() || !X.p.allFinite()) {
      throw FieldError(field + ".X_W_root", "not finite");
    }
    if ((X.R.transpose() * X.R - Mat3::Identity()).norm() > 1e-9 || X.R.determinant() <= 0.0) {
      throw FieldError(field + ".X_W_root", "not a rotation");
    }
  }
}

// Appends `value` with `decimals` digits after the point; values that round to zero print as 0.
class NumberWriter {
 public:
  explicit NumberWriter(int decimals)
      : decimals_(decimals), zero_below_(0.5 * std::pow(10.0, -decimals)) {}
  void append(std::string& out, double value) const {
    if (std::fabs(value) < zero_below_) value = 0.0;
    // A finite double in fixed notation: at most 309 integer digits, the point, 15 decimals.
    std::array<char, 400> buffer;
    const auto [end, error] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value,
                                            std::chars_format::fixed, decimals_);
    STANCE_ASSERT(error == std::errc());
    out.append(buffer.data(), end);
  }
  void append(std::string& out, const Vec3& v) const {
    for (int i = 0; i < 3; ++i) {
      if (i > 0) out += ' ';
      append(out, v[i]);
    }
  }

 private:
  int decimals_;
  double zero_below_;
};

constexpr const char* kPositionChannels = "Xposition Yposition Zposition";

void write_hierarchy(const Model& model, const Skeleton& sk, const BvhOptions& options,
                     double scale, const NumberWriter& number, std::string& out) {
  const std::string rotations = bvh_rotation_channels(options.rotation_order);
  // Recursive writer of one node and its subtree at `depth` levels of indentation.
  auto write_node = [&](auto&& self, int s, int depth) -> void {
    const std::string indent(2 * static_cast<std::size_t>(depth), ' ');
    if (s == model.root_segment) {
      out += "ROOT " + model.segment_names[s] + "\n";
    } else {
      out += indent + "JOINT " + model.joint_names[model.segment_joint[s]] + "\n";
    }
    out += indent + "{\n";
    out += indent + "  OFFSET ";
    number.append(out, Vec3(scale * sk.offset[s]));
    out += "\n" + indent + "  CHANNELS ";
    out += sk.has_position[s] ? "6 " + std::string(kPositionChannels) + " " + rotations
                              : "3 " + rotations;
    out += "\n";
    for (int child : sk.kids[s]) self(self, child, depth + 1);
    if (sk.kids[s].empty()) {
      out += indent + "  End Site\n" + indent + "  {\n" + indent + "    OFFSET ";
      number.append(out, Vec3(scale * sk.end_offset[s]));
      out += "\n" + indent + "  }\n";
    }
    out += indent + "}\n";
  };
  out += "HIERARCHY\n";
  write_node(write_node, model.root_segment, 0);
}

}  // namespace

const char* bvh_rotation_channels(BvhRotationOrder order) {
  switch (order) {
    case BvhRotationOrder::kXYZ:
      return "Xrotation Yrotation Zrotation";
    case BvhRotationOrder::kXZY:
      return "Xrotation Zrotation Yrotation";
    case BvhRotationOrder::kYXZ:
      return "Yrotation Xrotation Zrotation";
    case BvhRotationOrder::kYZX:
      return "Yrotation Zrotation Xrotation";
    case BvhRotationOrder::kZXY:
      return "Zrotation Xrotation Yrotation";
    case BvhRotationOrder::kZYX:
      return "Zrotation Yrotation Xrotation";
  }
  throw FieldError("rotation_order", "unknown rotation order");
}

void write_bvh(const Model& model, std::span<const Data> frames, const BvhOptions& options,
               std::ostream& out) {
  validate(model, frames, options);
  const Skeleton sk = make_skeleton(model);
  const EulerAxes axes = euler_axes(options.rotation_order);
  const double scale = options.units == BvhUnits::kCentimetres ? 100.0 : 1.0;
  const NumberWriter number(options.decimals);

  std::string text;
  write_hierarchy(model, sk, options, scale, number, text);
  text += "MOTION\nFrames: " + std::to_string(frames.size()) + "\nFrame Time: ";
  {
    std::array<char, 64> buffer;
    const auto [end, error] =
        std::to_chars(buffer.data(), buffer.data() + buffer.size(), 1.0 / options.fps);
    STANCE_ASSERT(error == std::errc());
    text.append(buffer.data(), end);
  }
  text += "\n";
  out << text;

  // Each frame: forward kinematics from its q and rooting, then every node's channels.
  Data posture(model);
  std::vector<Vec3> previous(model.nsegments(), Vec3::Zero());  // last Euler angles, rad
  std::vector<Mat3> R_W_node(model.nsegments());                // node frames in world
  for (const Data& frame : frames) {
    posture.q = frame.q;
    if (posture.root_site != frame.root_site) {
      set_root(model, posture, frame.root_site, frame.X_W_root);
    } else {
      posture.X_W_root = frame.X_W_root;
      forward_kinematics(model, posture);
    }
    for (int s = 0; s < model.nsegments(); ++s) {
      R_W_node[s] = posture.X_WS[s].R * sk.R_WS_rest[s].transpose();
    }
    text.clear();
    for (const int s : sk.order) {
      Mat3 R_parent_node;
      if (s == model.root_segment) {
        R_parent_node = R_W_node[s];
        number.append(text, Vec3(scale * posture.X_WS[s].p));
        text += ' ';
      } else {
        const int parent = model.joint_parent[model.segment_joint[s]];
        R_parent_node = R_W_node[parent].transpose() * R_W_node[s];
        if (sk.has_position[s]) {
          const Vec3 p =
              R_W_node[parent].transpose() * (posture.X_WS[s].p - posture.X_WS[parent].p);
          number.append(text, Vec3(scale * p));
          text += ' ';
        }
      }
      previous[s] = euler_angles(R_parent_node, axes, previous[s]);
      number.append(text, Vec3(kDegrees * previous[s]));
      text += s == sk.order.back() ? '\n' : ' ';
    }
    out << text;
  }
}

std::string bvh_string(const Model& model, std::span<const Data> frames,
                       const BvhOptions& options) {
  std::ostringstream out;
  write_bvh(model, frames, options, out);
  return std::move(out).str();
}

}  // namespace stance
