#include "scene/json_io.hpp"

#include <algorithm>
#include <cmath>

#include "common/check.hpp"

namespace stance::io {

std::string join(std::string_view prefix, std::string_view key) {
  if (prefix.empty()) return std::string(key);
  std::string out(prefix);
  out += '.';
  out += key;
  return out;
}

void expect_object(const Json& value, std::string_view prefix,
                   std::initializer_list<std::string_view> allowed) {
  if (!value.is_object()) throw FieldError(std::string(prefix), "expected an object");
  for (auto it = value.begin(); it != value.end(); ++it) {
    if (std::find(allowed.begin(), allowed.end(), it.key()) == allowed.end()) {
      throw FieldError(join(prefix, it.key()), "unknown field");
    }
  }
}

const Json* member(const Json& obj, std::string_view key) {
  if (!obj.is_object()) return nullptr;
  const auto it = obj.find(key);
  if (it == obj.end() || it->is_null()) return nullptr;
  return &*it;
}

double number(const Json& value, const std::string& field, double lo, double hi) {
  if (!value.is_number()) throw FieldError(field, "expected a number");
  const double x = value.get<double>();
  if (!std::isfinite(x)) throw FieldError(field, "not a finite number");
  if (x < lo || x > hi) {
    throw FieldError(field, "must be between " + Json(lo).dump() + " and " + Json(hi).dump());
  }
  return x;
}

double number_at(const Json& obj, std::string_view key, std::string_view prefix,
                 std::optional<double> fallback, double lo, double hi) {
  const Json* v = member(obj, key);
  if (v == nullptr) {
    if (!fallback) throw FieldError(join(prefix, key), "missing");
    return *fallback;
  }
  return number(*v, join(prefix, key), lo, hi);
}

std::uint64_t count(const Json& value, const std::string& field, std::uint64_t hi) {
  if (!value.is_number_integer() ||
      (value.is_number_integer() && value.get<std::int64_t>() < 0 && !value.is_number_unsigned())) {
    throw FieldError(field, "expected a non-negative integer");
  }
  const std::uint64_t x = value.get<std::uint64_t>();
  if (x > hi) throw FieldError(field, "must be at most " + std::to_string(hi));
  return x;
}

bool boolean(const Json& value, const std::string& field) {
  if (!value.is_boolean()) throw FieldError(field, "expected true or false");
  return value.get<bool>();
}

std::string string(const Json& value, const std::string& field, std::size_t max_size) {
  if (!value.is_string()) throw FieldError(field, "expected a string");
  std::string s = value.get<std::string>();
  if (s.size() > max_size) {
    throw FieldError(field, "longer than " + std::to_string(max_size) + " characters");
  }
  return s;
}

namespace {

template <int N>
Eigen::Matrix<double, N, 1> numbers(const Json& value, const std::string& field, double limit,
                                    const char* shape) {
  if (!value.is_array() || value.size() != N) throw FieldError(field, shape);
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) {
    v[i] = number(value[static_cast<std::size_t>(i)], field + "[" + std::to_string(i) + "]", -limit,
                  limit);
  }
  return v;
}

}  // namespace

Vec3 vec3(const Json& value, const std::string& field, double limit) {
  return numbers<3>(value, field, limit, "expected an array of 3 numbers [x, y, z]");
}

Mat3 quaternion(const Json& value, const std::string& field) {
  const Eigen::Vector4d v =
      numbers<4>(value, field, 2.0, "expected an array of 4 numbers [x, y, z, w]");
  const double n = v.norm();
  if (std::abs(n - 1.0) > 1e-3) throw FieldError(field, "not a unit quaternion");
  return Eigen::Quaterniond(v[3] / n, v[0] / n, v[1] / n, v[2] / n).toRotationMatrix();
}

Json to_json(const Vec3& v) { return Json::array({v.x(), v.y(), v.z()}); }

Eigen::Vector4d quaternion_xyzw(const Mat3& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return q.coeffs();  // Eigen stores x, y, z, w
}

Json quaternion_json(const Mat3& R) {
  const Eigen::Vector4d q = quaternion_xyzw(R);
  return Json::array({q[0], q[1], q[2], q[3]});
}

}  // namespace stance::io
