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
  factor_start_.push_back(0);
  for (int k = 0; k < K; ++k) {
    for (int j = 0; j < n; ++j) {
      if (E_(k, j) == 0) continue;
      factor_index_.push_back(j);
      factor_power_.push_back(E_(k, j));
    }
    factor_start_.push_back(static_cast<int>(factor_index_.size()));
  }
  // degree ≤ 2: φ_k = xp[i] xp[j], xp = (x, 1), i ≤ j (x_i², x_i x_j, x_i · 1 or 1 · 1)
  quadratic_ = K == 0 || E_.rowwise().sum().maxCoeff() <= 2;
  xp_ = VectorXd::Ones(n + 1);
  for (int k = 0; k < K && quadratic_; ++k) {
    int first = n, second = n;
    for (int j = n - 1; j >= 0; --j)
      for (int p = 0; p < E_(k, j); ++p) (second == n ? second : first) = j;
    pair_.push_back(first);
    pair_.push_back(second);
  }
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

void Polynomial::value(const VectorXd &x, VectorXd &h) {
  // φ_k = Π_j x_j^e_kj over the factors with e_kj > 0, in the order of j: the product
  // numpy takes, less its factors of 1 (which change no bit)
  const int K = static_cast<int>(E_.rows()), n = static_cast<int>(E_.cols());
  phi_.resize(K);
  if (quadratic_) {
    xp_.head(n) = x;  // xp_[n] = 1: the factor of an absent variable
    for (int k = 0; k < K; ++k) phi_[k] = xp_[pair_[2 * k]] * xp_[pair_[2 * k + 1]];
  } else {
    for (int k = 0; k < K; ++k) {
      double p = 1.0;
      for (int f = factor_start_[k]; f < factor_start_[k + 1]; ++f) p *= ipow(x[factor_index_[f]], factor_power_[f]);
      phi_[k] = p;
    }
  }
  h.noalias() = F_.lazyProduct(phi_);
}

void Polynomial::differential(const VectorXd &x, MatrixXd &Dh) {
  const int K = static_cast<int>(E_.rows()), n = static_cast<int>(E_.cols()), r = static_cast<int>(F_.rows());
  Dh.resize(r, n);
  if (affine_) {
    Sx_.noalias() = S_.lazyProduct(x);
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
