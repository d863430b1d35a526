#pragma once
/// A small BVH reader for tests, written from the format's description and independent of the
/// exporter: it parses HIERARCHY and MOTION and poses the skeleton by composing, per node,
/// translate(OFFSET [+ position channels]) * rotations in the order the channels are listed, each
/// an angle in degrees about the node's X, Y or Z axis (Eigen::AngleAxis, no Euler code shared).

#include <cmath>
#include <cstddef>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace stance::testing {

/// One ROOT, JOINT or End Site of a BVH file.
struct BvhNode {
  std::string name;                   ///< node name; "<parent>/End Site" for an End Site
  int parent = -1;                    ///< index of the parent node, -1 for the root
  bool end_site = false;              ///< an End Site (no channels)
  Eigen::Vector3d offset;             ///< OFFSET, file units
  std::vector<std::string> channels;  ///< channel names as listed
  int first_channel = 0;              ///< index of its first value in a MOTION line
};

/// A parsed BVH file.
struct Bvh {
  std::vector<BvhNode> nodes;               ///< in file order; a parent precedes its children
  int frames = 0;                           ///< "Frames:"
  double frame_time = 0.0;                  ///< "Frame Time:", s
  int channel_count = 0;                    ///< values per MOTION line
  std::vector<std::vector<double>> motion;  ///< [frames][channel_count]

  /// Index of the node named `name` (not End Sites); throws when absent.
  int node(const std::string& name) const {
    for (std::size_t n = 0; n < nodes.size(); ++n) {
      if (!nodes[n].end_site && nodes[n].name == name) return static_cast<int>(n);
    }
    throw std::runtime_error("bvh: no node '" + name + "'");
  }
  /// Index of the End Site under node `name`; throws when absent.
  int end_site_of(const std::string& name) const {
    const int parent = node(name);
    for (std::size_t n = 0; n < nodes.size(); ++n) {
      if (nodes[n].end_site && nodes[n].parent == parent) return static_cast<int>(n);
    }
    throw std::runtime_error("bvh: no End Site under '" + name + "'");
  }
};

/// How position channels of a node combine with its OFFSET.
enum class BvhPositionMode {
  kAddToOffset,    ///< translation = OFFSET + channels (the common reading)
  kReplaceOffset,  ///< translation = channels (Blender's importer)
};

namespace bvh_detail {

class Tokens {
 public:
  explicit Tokens(const std::string& text) {
    std::istringstream in(text);
    std::string token;
    while (in >> token) tokens_.push_back(token);
  }
  bool done() const { return next_ >= tokens_.size(); }
  const std::string& peek() const {
    if (done()) throw std::runtime_error("bvh: unexpected end of file");
    return tokens_[next_];
  }
  std::string take() {
    std::string token = peek();
    ++next_;
    return token;
  }
  void expect(const std::string& token) {
    const std::string got = take();
    if (got != token) throw std::runtime_error("bvh: expected '" + token + "', got '" + got + "'");
  }
  double number() {
    const std::string token = take();
    std::size_t used = 0;
    const double value = std::stod(token, &used);
    if (used != token.size()) throw std::runtime_error("bvh: bad number '" + token + "'");
    return value;
  }

 private:
  std::vector<std::string> tokens_;
  std::size_t next_ = 0;
};

inline Eigen::Vector3d read_offset(Tokens& t) {
  t.expect("OFFSET");
  Eigen::Vector3d offset;
  for (int i = 0; i < 3; ++i) offset[i] = t.number();
  return offset;
}

// Reads the body "{ OFFSET ... CHANNELS ... children }" of node `index`.
inline void read_node_body(Tokens& t, Bvh& bvh, int index) {
  t.expect("{");
  bvh.nodes[index].offset = read_offset(t);
  t.expect("CHANNELS");
  const int count = std::stoi(t.take());
  bvh.nodes[index].first_channel = bvh.channel_count;
  for (int c = 0; c < count; ++c) bvh.nodes[index].channels.push_back(t.take());
  bvh.channel_count += count;
  while (t.peek() != "}") {
    const std::string kind = t.take();
    if (kind == "JOINT") {
      BvhNode child;
      child.name = t.take();
      child.parent = index;
      bvh.nodes.push_back(child);
      read_node_body(t, bvh, static_cast<int>(bvh.nodes.size()) - 1);
    } else if (kind == "End") {
      t.expect("Site");
      BvhNode end;
      end.name = bvh.nodes[index].name + "/End Site";
      end.parent = index;
      end.end_site = true;
      t.expect("{");
      end.offset = read_offset(t);
      t.expect("}");
      bvh.nodes.push_back(end);
    } else {
      throw std::runtime_error("bvh: unexpected '" + kind + "' in a node");
    }
  }
  t.expect("}");
}

}  // namespace bvh_detail

/// Parses BVH text; throws std::runtime_error on anything malformed.
inline Bvh parse_bvh(const std::string& text) {
  bvh_detail::Tokens t(text);
  Bvh bvh;
  t.expect("HIERARCHY");
  t.expect("ROOT");
  BvhNode root;
  root.name = t.take();
  bvh.nodes.push_back(root);
  bvh_detail::read_node_body(t, bvh, 0);
  t.expect("MOTION");
  t.expect("Frames:");
  bvh.frames = std::stoi(t.take());
  t.expect("Frame");
  t.expect("Time:");
  bvh.frame_time = t.number();
  for (int f = 0; f < bvh.frames; ++f) {
    std::vector<double> line(bvh.channel_count);
    for (double& value : line) value = t.number();
    bvh.motion.push_back(std::move(line));
  }
  if (!t.done()) throw std::runtime_error("bvh: values after the last frame");
  return bvh;
}

/// World pose of every node (End Sites included) at frame `f`: rotation and origin, file units.
struct BvhPose {
  std::vector<Eigen::Matrix3d> R;  ///< [nodes] node frame in world
  std::vector<Eigen::Vector3d> p;  ///< [nodes] node origin in world, file units
};

/// Poses the skeleton at frame `f` (f = -1: every channel zero, the rest skeleton).
inline BvhPose pose_bvh(const Bvh& bvh, int f,
                        BvhPositionMode mode = BvhPositionMode::kAddToOffset) {
  BvhPose pose;
  pose.R.resize(bvh.nodes.size());
  pose.p.resize(bvh.nodes.size());
  for (std::size_t n = 0; n < bvh.nodes.size(); ++n) {
    const BvhNode& node = bvh.nodes[n];
    Eigen::Vector3d translation = node.offset;
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
    bool replaced = false;
    for (std::size_t c = 0; c < node.channels.size(); ++c) {
      const double value = f < 0 ? 0.0 : bvh.motion[f][node.first_channel + c];
      const std::string& name = node.channels[c];
      const int axis = name[0] - 'X';
      if (axis < 0 || axis > 2) throw std::runtime_error("bvh: bad channel '" + name + "'");
      if (name.substr(1) == "position") {
        if (mode == BvhPositionMode::kReplaceOffset && !replaced) {
          translation.setZero();
          replaced = true;
        }
        translation[axis] += value;
      } else if (name.substr(1) == "rotation") {
        rotation = rotation * Eigen::AngleAxisd(value * M_PI / 180.0, Eigen::Vector3d::Unit(axis));
      } else {
        throw std::runtime_error("bvh: bad channel '" + name + "'");
      }
    }
    if (node.parent < 0) {
      pose.R[n] = rotation;
      pose.p[n] = translation;
    } else {
      pose.R[n] = pose.R[node.parent] * rotation;
      pose.p[n] = pose.R[node.parent] * translation + pose.p[node.parent];
    }
  }
  return pose;
}

}  // namespace stance::testing
