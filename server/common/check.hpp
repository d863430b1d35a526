#pragma once
/// The three kinds of check Stance uses, in one place.
///  - `FieldError`: thrown at the edges (loading a figure, applying an edit) with the path of the
///    offending field and what is wrong with it, so the protocol can turn it into a structured
///    error.
///  - `STANCE_ASSERT`: an internal invariant; failing it is a bug, so it aborts with the location.
///  - Loop guards (non-finite values in a solve) are not exceptions: the solver restores its last
///    good posture and reports a status; see solver/solve_result.hpp.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace stance {

/// A bad input value: `field` is a path such as `joints[12].dofs[1].axis`, `problem` says what is
/// wrong with it (`not a unit vector`). `what()` is "field: problem".
class FieldError : public std::runtime_error {
 public:
  FieldError(std::string field, std::string problem)
      : std::runtime_error(field.empty() ? problem : field + ": " + problem),
        field_(std::move(field)),
        problem_(std::move(problem)) {}
  /// Path of the offending field, empty when the input as a whole is wrong.
  const std::string& field() const { return field_; }
  /// What is wrong with it, in a few words.
  const std::string& problem() const { return problem_; }

 private:
  std::string field_;
  std::string problem_;
};

/// True when every coefficient of an Eigen expression (or a scalar) is finite.
template <typename T>
bool all_finite(const T& value) {
  if constexpr (std::is_arithmetic_v<T>) {
    return std::isfinite(value);
  } else {
    return value.allFinite();
  }
}

[[noreturn]] inline void assertion_failed(const char* condition, const char* file, int line) {
  std::fprintf(stderr, "stance: internal invariant violated: %s at %s:%d\n", condition, file, line);
  std::abort();
}

}  // namespace stance

/// Internal invariant: aborts with the condition and location when false. Always on.
#define STANCE_ASSERT(condition) \
  ((condition) ? static_cast<void>(0) : ::stance::assertion_failed(#condition, __FILE__, __LINE__))
