#include "figure/figure_json.hpp"

#include <cmath>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <string_view>
#include <utility>

#include "common/check.hpp"

namespace stance {
namespace {

using Json = nlohmann::json;

constexpr std::string_view kFormat = "stance.figure";
constexpr int kVersion = 1;

// ---- paths ----

/// Path of member `key` of the value at `path` ("joints[3]" + "name" -> "joints[3].name").
std::string member_path(const std::string& path, std::string_view key) {
  std::string result = path;
  if (!result.empty()) result += '.';
  result += key;
  return result;
}

/// Path of element `index` of the array at `path` ("joints" + 3 -> "joints[3]").
std::string element_path(const std::string& path, std::size_t index) {
  return path + "[" + std::to_string(index) + "]";
}

// ---- reading ----

std::string read_string(const Json& json, const std::string& path) {
  if (!json.is_string()) throw FieldError(path, "expected a string");
  return json.get<std::string>();
}

double read_number(const Json& json, const std::string& path) {
  if (!json.is_number()) throw FieldError(path, "expected a number");
  const double value = json.get<double>();
  if (!std::isfinite(value)) throw FieldError(path, "not a finite number");
  return value;
}

/// An array of exactly `size` finite numbers; `shape` names it in the error.
template <int kSize>
Eigen::Matrix<double, kSize, 1> read_numbers(const Json& json, const std::string& path,
                                             const char* shape) {
  if (!json.is_array() || json.size() != static_cast<std::size_t>(kSize)) {
    throw FieldError(path, shape);
  }
  for (const Json& element : json) {
    if (!element.is_number()) throw FieldError(path, shape);
  }
  Eigen::Matrix<double, kSize, 1> values;
  for (int i = 0; i < kSize; ++i) {
    values[i] = read_number(json[static_cast<std::size_t>(i)],
                            element_path(path, static_cast<std::size_t>(i)));
  }
  return values;
}

Vec3 read_vec3(const Json& json, const std::string& path) {
  return read_numbers<3>(json, path, "expected an array of 3 numbers");
}

/// [x, y, z, w]; not normalised (build_model checks the norm).
Quat read_quat(const Json& json, const std::string& path) {
  const Eigen::Vector4d xyzw =
      read_numbers<4>(json, path, "expected an array of 4 numbers [x, y, z, w]");
  return Quat(xyzw[3], xyzw[0], xyzw[1], xyzw[2]);
}

/// The members of one JSON object: checks that it is an object with no key outside `known`, then
/// reads members by name, naming their paths in errors.
class ObjectReader {
 public:
  ObjectReader(const Json& json, std::string path, std::initializer_list<std::string_view> known)
      : json_(json), path_(std::move(path)) {
    if (!json_.is_object()) throw FieldError(path_, "expected an object");
    for (const auto& item : json_.items()) {
      bool is_known = false;
      for (const std::string_view key : known) is_known = is_known || key == item.key();
      if (!is_known) throw FieldError(member_path(path_, item.key()), "unknown field");
    }
  }

  /// Path of member `key`.
  std::string path(std::string_view key) const { return member_path(path_, key); }

  /// Member `key`, or nullptr when absent.
  const Json* find(std::string_view key) const {
    const auto it = json_.find(std::string(key));
    return it == json_.end() ? nullptr : &*it;
  }

  /// Member `key`; throws FieldError(path, "missing") when absent.
  const Json& at(std::string_view key) const {
    const Json* value = find(key);
    if (value == nullptr) throw FieldError(path(key), "missing");
    return *value;
  }

  std::string string(std::string_view key) const { return read_string(at(key), path(key)); }
  double number(std::string_view key) const { return read_number(at(key), path(key)); }
  Vec3 vec3(std::string_view key) const { return read_vec3(at(key), path(key)); }

  std::string string_or(std::string_view key, std::string fallback) const {
    const Json* value = find(key);
    return value == nullptr ? std::move(fallback) : read_string(*value, path(key));
  }
  double number_or(std::string_view key, double fallback) const {
    const Json* value = find(key);
    return value == nullptr ? fallback : read_number(*value, path(key));
  }
  Quat quat_or_identity(std::string_view key) const {
    const Json* value = find(key);
    return value == nullptr ? Quat::Identity() : read_quat(*value, path(key));
  }

  /// Member `key` checked to be an array (required unless `optional`); nullptr when absent.
  const Json* array(std::string_view key, bool optional = false) const {
    const Json* value = optional ? find(key) : &at(key);
    if (value != nullptr && !value->is_array()) throw FieldError(path(key), "expected an array");
    return value;
  }

  /// Member `key` checked to be an object; nullptr when absent (it is optional).
  const Json* optional_object(std::string_view key) const {
    const Json* value = find(key);
    if (value != nullptr && !value->is_object()) {
      throw FieldError(path(key), "expected an object");
    }
    return value;
  }

 private:
  const Json& json_;
  std::string path_;
};

DofKind read_kind(const Json& json, const std::string& path) {
  const std::string kind = read_string(json, path);
  if (kind == "rotation") return DofKind::kRotation;
  if (kind == "translation") return DofKind::kTranslation;
  throw FieldError(path, "unknown kind '" + kind + "' (rotation, translation)");
}

DofSpec read_dof(const Json& json, const std::string& path) {
  const ObjectReader object(json, path, {"name", "kind", "axis", "lower", "upper", "rest"});
  DofSpec dof;
  dof.name = object.string("name");
  dof.kind = read_kind(object.at("kind"), object.path("kind"));
  dof.axis = object.vec3("axis");
  dof.lower = object.number("lower");
  dof.upper = object.number("upper");
  dof.rest = object.number_or("rest", 0.0);
  return dof;
}

SegmentSpec read_segment(const Json& json, const std::string& path) {
  const ObjectReader object(json, path, {"name", "mass", "com"});
  return SegmentSpec{object.string("name"), object.number("mass"), object.vec3("com")};
}

JointSpec read_joint(const Json& json, const std::string& path) {
  const ObjectReader object(json, path,
                            {"name", "parent", "child", "position", "orientation", "dofs"});
  JointSpec joint;
  joint.name = object.string("name");
  joint.parent = object.string("parent");
  joint.child = object.string("child");
  joint.position = object.vec3("position");
  joint.orientation = object.quat_or_identity("orientation");
  const Json& dofs = *object.array("dofs");
  for (std::size_t i = 0; i < dofs.size(); ++i) {
    joint.dofs.push_back(read_dof(dofs[i], element_path(object.path("dofs"), i)));
  }
  return joint;
}

SiteSpec read_site(const Json& json, const std::string& path) {
  const ObjectReader object(json, path, {"name", "segment", "position", "orientation"});
  return SiteSpec{object.string("name"), object.string("segment"), object.vec3("position"),
                  object.quat_or_identity("orientation")};
}

void check_format_and_version(const ObjectReader& object) {
  const std::string format = object.string("format");
  if (format != kFormat) {
    throw FieldError("format", "unknown format '" + format + "' (stance.figure)");
  }
  const Json& version = object.at("version");
  if (!version.is_number()) throw FieldError("version", "expected a number");
  if (version.get<double>() != kVersion) {
    throw FieldError("version", "unsupported version " + version.dump() + " (1)");
  }
}

FigureSpec read_figure(const Json& json) {
  const ObjectReader object(
      json, "",
      {"format", "version", "name", "root_segment", "root_position", "root_orientation",
       "default_root_site", "metadata", "groups", "segments", "joints", "sites"});
  check_format_and_version(object);
  FigureSpec spec;
  spec.name = object.string("name");
  spec.root_segment = object.string("root_segment");
  spec.root_position = object.vec3("root_position");
  spec.root_orientation = object.quat_or_identity("root_orientation");
  spec.default_root_site = object.string_or("default_root_site", "");
  if (const Json* metadata = object.optional_object("metadata")) {
    for (const auto& item : metadata->items()) {
      spec.metadata[item.key()] = read_string(item.value(), member_path("metadata", item.key()));
    }
  }
  if (const Json* groups = object.optional_object("groups")) {
    for (const auto& item : groups->items()) {
      const std::string path = member_path("groups", item.key());
      if (!item.value().is_array()) throw FieldError(path, "expected an array");
      std::vector<std::string>& names = spec.groups[item.key()];
      for (std::size_t i = 0; i < item.value().size(); ++i) {
        names.push_back(read_string(item.value()[i], element_path(path, i)));
      }
    }
  }
  const Json& segments = *object.array("segments");
  for (std::size_t i = 0; i < segments.size(); ++i) {
    spec.segments.push_back(read_segment(segments[i], element_path("segments", i)));
  }
  const Json& joints = *object.array("joints");
  for (std::size_t i = 0; i < joints.size(); ++i) {
    spec.joints.push_back(read_joint(joints[i], element_path("joints", i)));
  }
  if (const Json* sites = object.array("sites", /*optional=*/true)) {
    for (std::size_t i = 0; i < sites->size(); ++i) {
      spec.sites.push_back(read_site((*sites)[i], element_path("sites", i)));
    }
  }
  return spec;
}

/// nlohmann's message without its "[json.exception.parse_error.101] " prefix.
std::string without_exception_id(const char* what) {
  const std::string_view message(what);
  const std::size_t end = message.find("] ");
  return std::string(message.starts_with("[json.exception.") && end != std::string_view::npos
                         ? message.substr(end + 2)
                         : message);
}

// ---- writing ----

/// Writes a FigureSpec as `J` (nlohmann::json, or ordered_json for files), checking that every
/// number is finite.
template <typename J>
class FigureWriter {
 public:
  J figure(const FigureSpec& spec) const {
    J json = J::object();
    json["format"] = std::string(kFormat);
    json["version"] = kVersion;
    json["name"] = spec.name;
    json["root_segment"] = spec.root_segment;
    json["root_position"] = vec3(spec.root_position, "root_position");
    json["root_orientation"] = quat(spec.root_orientation, "root_orientation");
    json["default_root_site"] = spec.default_root_site;
    json["metadata"] = J::object();
    for (const auto& [key, text] : spec.metadata) json["metadata"][key] = text;
    json["groups"] = J::object();
    for (const auto& [key, names] : spec.groups) {
      J& group = json["groups"][key] = J::array();
      for (const std::string& name : names) group.push_back(name);
    }
    json["segments"] = J::array();
    for (std::size_t i = 0; i < spec.segments.size(); ++i) {
      json["segments"].push_back(segment(spec.segments[i], element_path("segments", i)));
    }
    json["joints"] = J::array();
    for (std::size_t i = 0; i < spec.joints.size(); ++i) {
      json["joints"].push_back(joint(spec.joints[i], element_path("joints", i)));
    }
    json["sites"] = J::array();
    for (std::size_t i = 0; i < spec.sites.size(); ++i) {
      json["sites"].push_back(site(spec.sites[i], element_path("sites", i)));
    }
    return json;
  }

 private:
  static double number(double value, const std::string& path) {
    if (!std::isfinite(value)) throw FieldError(path, "not a finite number");
    return value;
  }

  static J vec3(const Vec3& v, const std::string& path) {
    J json = J::array();
    for (std::size_t i = 0; i < 3; ++i) {
      json.push_back(number(v[static_cast<Eigen::Index>(i)], element_path(path, i)));
    }
    return json;
  }

  static J quat(const Quat& q, const std::string& path) {
    const double xyzw[4] = {q.x(), q.y(), q.z(), q.w()};
    J json = J::array();
    for (std::size_t i = 0; i < 4; ++i) json.push_back(number(xyzw[i], element_path(path, i)));
    return json;
  }

  static J segment(const SegmentSpec& segment, const std::string& path) {
    J json = J::object();
    json["name"] = segment.name;
    json["mass"] = number(segment.mass, member_path(path, "mass"));
    json["com"] = vec3(segment.com, member_path(path, "com"));
    return json;
  }

  static J dof(const DofSpec& dof, const std::string& path) {
    J json = J::object();
    json["name"] = dof.name;
    json["kind"] = dof.kind == DofKind::kTranslation ? "translation" : "rotation";
    json["axis"] = vec3(dof.axis, member_path(path, "axis"));
    json["lower"] = number(dof.lower, member_path(path, "lower"));
    json["upper"] = number(dof.upper, member_path(path, "upper"));
    json["rest"] = number(dof.rest, member_path(path, "rest"));
    return json;
  }

  static J joint(const JointSpec& joint, const std::string& path) {
    J json = J::object();
    json["name"] = joint.name;
    json["parent"] = joint.parent;
    json["child"] = joint.child;
    json["position"] = vec3(joint.position, member_path(path, "position"));
    json["orientation"] = quat(joint.orientation, member_path(path, "orientation"));
    json["dofs"] = J::array();
    for (std::size_t i = 0; i < joint.dofs.size(); ++i) {
      json["dofs"].push_back(dof(joint.dofs[i], element_path(member_path(path, "dofs"), i)));
    }
    return json;
  }

  static J site(const SiteSpec& site, const std::string& path) {
    J json = J::object();
    json["name"] = site.name;
    json["segment"] = site.segment;
    json["position"] = vec3(site.position, member_path(path, "position"));
    json["orientation"] = quat(site.orientation, member_path(path, "orientation"));
    return json;
  }
};

}  // namespace

FigureSpec parse_figure_json(const nlohmann::json& json) {
  try {
    return read_figure(json);
  } catch (const nlohmann::json::exception& e) {
    // Every access above is type-checked first; this is a safety net, never the normal path.
    throw FieldError("", std::string("unexpected JSON error: ") + without_exception_id(e.what()));
  }
}

FigureSpec parse_figure_text(const std::string& text) {
  Json json;
  try {
    json = Json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw FieldError("", "not valid JSON: " + without_exception_id(e.what()));
  }
  return parse_figure_json(json);
}

nlohmann::json figure_to_json(const FigureSpec& spec) {
  return FigureWriter<nlohmann::json>().figure(spec);
}

std::string figure_to_text(const FigureSpec& spec) {
  const nlohmann::ordered_json json = FigureWriter<nlohmann::ordered_json>().figure(spec);
  try {
    return json.dump(2) + "\n";
  } catch (const nlohmann::json::exception& e) {
    // Only a name that is not valid UTF-8 gets here.
    throw FieldError("", "cannot write: " + without_exception_id(e.what()));
  }
}

FigureSpec load_figure_file(const std::string& path) {
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) throw FieldError(path, "cannot open file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FieldError(path, "cannot open file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw FieldError(path, "cannot read file");
  try {
    return parse_figure_text(text.str());
  } catch (const FieldError& e) {
    // A text that is not JSON is named by its file; field errors keep their field paths.
    if (e.field().empty()) throw FieldError(path, e.problem());
    throw;
  }
}

void save_figure_file(const FigureSpec& spec, const std::string& path) {
  const std::string text = figure_to_text(spec);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw FieldError(path, "cannot open file for writing");
  out << text;
  out.close();
  if (!out) throw FieldError(path, "write failed");
}

}  // namespace stance
