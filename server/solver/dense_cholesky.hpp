#pragma once
/// In-place Cholesky factorisation and solve of a small symmetric positive-definite block, without
/// allocation (Eigen's LLT would allocate when the problem size changes between solves).

#include <cmath>

#include <Eigen/Core>

namespace stance::detail {

/// Factors the lower triangle of the n x n block A = L L^T in place. Returns false when A is not
/// numerically positive definite.
template <typename Matrix>
bool cholesky_in_place(Matrix& A, int n) {
  for (int j = 0; j < n; ++j) {
    double d = A(j, j);
    for (int k = 0; k < j; ++k) d -= A(j, k) * A(j, k);
    if (!(d > 0.0)) return false;
    d = std::sqrt(d);
    A(j, j) = d;
    const double inv = 1.0 / d;
    for (int i = j + 1; i < n; ++i) {
      double s = A(i, j);
      for (int k = 0; k < j; ++k) s -= A(i, k) * A(j, k);
      A(i, j) = s * inv;
    }
  }
  return true;
}

/// Solves L L^T x = b in place (b becomes x) with the factor from cholesky_in_place.
template <typename Matrix, typename Vector>
void cholesky_solve_in_place(const Matrix& L, int n, Vector& b) {
  for (int i = 0; i < n; ++i) {
    double s = b[i];
    for (int k = 0; k < i; ++k) s -= L(i, k) * b[k];
    b[i] = s / L(i, i);
  }
  for (int i = n - 1; i >= 0; --i) {
    double s = b[i];
    for (int k = i + 1; k < n; ++k) s -= L(k, i) * b[k];
    b[i] = s / L(i, i);
  }
}

}  // namespace stance::detail
