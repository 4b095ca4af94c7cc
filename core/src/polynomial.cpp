// Polynomial augmenting maps h = F φ(x) over monomials, and their differential.
#include <cmath>

#include "extjac/inverses.hpp"

namespace extjac {

namespace {
double ipow(double x, int e) {
  double out = 1.0;
  for (int a = 0; a < e; ++a) out *= x;
  return out;
}
}  // namespace

Polynomial::Polynomial(const Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> &exponents,
                       const MatrixXd &coefficients)
    : E_(exponents), F_(coefficients) {
  const int K = static_cast<int>(E_.rows()), n = static_cast<int>(E_.cols()), r = static_cast<int>(F_.rows());
  affine_ = K == 0 || E_.rowwise().sum().maxCoeff() <= 2;
  if (!affine_) return;
  // a linear monomial x_j gives its coefficient to b[:, j]; x_i x_j (i ≠ j) gives c x_j
  // to ∂_i and c x_i to ∂_j; x_i² gives 2 c x_i to ∂_i
  b_ = MatrixXd::Zero(r, n);
  S_ = MatrixXd::Zero(r * n, n);
  for (int k = 0; k < K; ++k) {
    const int degree = E_.row(k).sum();
    int first = -1, second = -1;
    for (int j = 0; j < n; ++j) {
      for (int p = 0; p < E_(k, j); ++p) (first < 0 ? first : second) = j;
    }
    for (int row = 0; row < r; ++row) {
      const double c = F_(row, k);
      if (degree == 1) {
        b_(row, first) += c;
      } else if (degree == 2 && first == second) {
        S_(row * n + first, first) += 2 * c;
      } else if (degree == 2) {
        S_(row * n + first, second) += c;
        S_(row * n + second, first) += c;
      }
    }
  }
}

VectorXd Polynomial::value(const VectorXd &x) const {
  const int K = static_cast<int>(E_.rows()), n = static_cast<int>(E_.cols());
  VectorXd phi(K);
  for (int k = 0; k < K; ++k) {
    double p = 1.0;
    for (int j = 0; j < n; ++j) p *= ipow(x[j], E_(k, j));
    phi[k] = p;
  }
  return F_ * phi;
}

void Polynomial::differential(const VectorXd &x, MatrixXd &Dh) {
  const int K = static_cast<int>(E_.rows()), n = static_cast<int>(E_.cols()), r = static_cast<int>(F_.rows());
  Dh.resize(r, n);
  if (affine_) {
    Sx_.noalias() = S_ * x;
    for (int row = 0; row < r; ++row) Dh.row(row) = b_.row(row) + Sx_.segment(row * n, n).transpose();
    return;
  }
  // ∂_j φ_k = e_kj x_j^(e_kj − 1) Π_{i≠j} x_i^e_ki, the product without division
  MatrixXd grad = MatrixXd::Zero(K, n);
  for (int k = 0; k < K; ++k) {
    for (int j = 0; j < n; ++j) {
      const int e = E_(k, j);
      if (e == 0) continue;
      double p = e * ipow(x[j], e - 1);
      for (int i = 0; i < n; ++i)
        if (i != j) p *= ipow(x[i], E_(k, i));
      grad(k, j) = p;
    }
  }
  Dh = F_ * grad;
}

}  // namespace extjac
