#pragma once
/// Reading protocol values out of JSON params and writing them back: every reader names the
/// field it failed on (FieldError with a path such as `target.position[2]`), rejects NaN and
/// infinity, and never reads past what it was asked for. Radians, metres, seconds; quaternions
/// [x, y, z, w]; +Y up, +Z forward.

#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "kinematics/pose.hpp"

namespace stance::io {

using Json = nlohmann::json;

/// "a.b" (or "b" when prefix is empty).
std::string join(std::string_view prefix, std::string_view key);

/// Throws FieldError(prefix, "expected an object") unless `value` is an object, and
/// FieldError(prefix.key, "unknown field") for a key not in `allowed`.
void expect_object(const Json& value, std::string_view prefix,
                   std::initializer_list<std::string_view> allowed);

/// The member `key` of object `obj`, or nullptr when absent (null counts as absent).
const Json* member(const Json& obj, std::string_view key);

/// A finite number in [lo, hi]; `field` names it in errors.
double number(const Json& value, const std::string& field, double lo = -1e9, double hi = 1e9);
/// obj[key] as number(), or `fallback` when absent; throws when required and absent.
double number_at(const Json& obj, std::string_view key, std::string_view prefix,
                 std::optional<double> fallback, double lo = -1e9, double hi = 1e9);
/// A non-negative integer no larger than hi.
std::uint64_t count(const Json& value, const std::string& field, std::uint64_t hi);
bool boolean(const Json& value, const std::string& field);
std::string string(const Json& value, const std::string& field, std::size_t max_size = 256);

/// [x, y, z], each finite with |v| <= limit (metres: far enough for any scene).
Vec3 vec3(const Json& value, const std::string& field, double limit = 1e4);
/// [x, y, z, w] with a norm within 1e-3 of 1 (normalised), as a rotation matrix.
Mat3 quaternion(const Json& value, const std::string& field);

Json to_json(const Vec3& v);
/// [x, y, z, w] of a rotation matrix.
Json quaternion_json(const Mat3& R);
/// The unit quaternion of R with w >= 0, as quaternion_json writes it: [x, y, z, w].
Eigen::Vector4d quaternion_xyzw(const Mat3& R);

}  // namespace stance::io
