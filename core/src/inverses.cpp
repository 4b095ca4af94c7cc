// The right inverses at one configuration (extjac.inverses' apply_one).
#include "extjac/inverses.hpp"

#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <cmath>
#include <limits>

namespace extjac {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Step not_a_step(int n) { return Step{VectorXd::Constant(n, kNaN), kInf, 0}; }

double norm1(const MatrixXd &A) { return A.cwiseAbs().colwise().sum().maxCoeff(); }
}  // namespace

double condition_2norm(const MatrixXd &A) {
  const Eigen::VectorXd s = Eigen::JacobiSVD<MatrixXd>(A).singularValues();
  const double smin = s[s.size() - 1];
  return smin > 0 ? s[0] / smin : kInf;
}

Step PseudoInverse::step(const VectorXd &, const MatrixXd &J, const VectorXd &v) {
  const int m = static_cast<int>(J.rows()), n = static_cast<int>(J.cols());
  if (damping_ > 0) {
    // damped least squares: the condition is that of J Jᵀ + λ² I, square-rooted (exact)
    const MatrixXd A = J * J.transpose() + damping_ * damping_ * MatrixXd::Identity(m, m);
    Eigen::LDLT<MatrixXd> ldlt(A);
    const double cond = std::sqrt(condition_2norm(A));
    if (ldlt.info() != Eigen::Success || !std::isfinite(cond)) return not_a_step(n);
    return Step{J.transpose() * ldlt.solve(v), cond, 0};
  }
  // Jᵀ = Q R, J^{P#} v = Q R^{-T} v: forming J Jᵀ would square the condition number.
  // Householder QR by hand: Eigen's blocked HouseholderQR costs several times more
  // on these small matrices than the arithmetic itself.
  A_ = J.transpose();
  beta_.resize(m);
  diag_.resize(m);
  for (int j = 0; j < m; ++j) {
    const double norm = A_.col(j).tail(n - j).norm();
    if (!(norm > 0) || !std::isfinite(norm)) return not_a_step(n);  // a zero column: R_jj = 0
    const double alpha = A_(j, j) > 0 ? -norm : norm;
    A_(j, j) -= alpha;  // the column below the diagonal now holds the reflector v_j
    beta_[j] = 1.0 / (norm * (norm + std::abs(A_(j, j) + alpha)));  // 2 / vᵀv, as vᵀv = 2‖x‖(‖x‖ + |x_0|)
    for (int c = j + 1; c < m; ++c) {
      const double s = beta_[j] * A_.col(j).tail(n - j).dot(A_.col(c).tail(n - j));
      A_.col(c).tail(n - j) -= s * A_.col(j).tail(n - j);
    }
    diag_[j] = alpha;
  }
  // R: diag_ on the diagonal, A_ above it
  R_.setZero(m, m);
  for (int j = 0; j < m; ++j) {
    R_(j, j) = diag_[j];
    for (int r = 0; r < j; ++r) R_(r, j) = A_(r, j);
  }
  Rinv_.setIdentity(m, m);
  R_.triangularView<Eigen::Upper>().solveInPlace(Rinv_);
  const double kappa1 = norm1(R_) * norm1(Rinv_);
  if (!std::isfinite(kappa1)) return not_a_step(n);
  y_.setZero(n);
  y_.head(m) = v;
  R_.transpose().triangularView<Eigen::Lower>().solveInPlace(y_.head(m));
  for (int j = m - 1; j >= 0; --j) {  // y ← H_0 ⋯ H_{m−1} y
    const double s = beta_[j] * A_.col(j).tail(n - j).dot(y_.tail(n - j));
    y_.tail(n - j) -= s * A_.col(j).tail(n - j);
  }
  return Step{y_, screened(kappa1, J), 0};
}

Step extended_step(const MatrixXd &J, const MatrixXd &Dh, const VectorXd &v, double cond_max,
                   ExtendedWorkspace &w) {
  const int m = static_cast<int>(J.rows()), n = static_cast<int>(J.cols());
  w.A.resize(n, n);
  w.A.topRows(m) = J;
  w.A.bottomRows(n - m) = Dh;
  if (!w.A.allFinite()) return not_a_step(n);
  w.lu.compute(w.A);
  const MatrixXd &U = w.lu.matrixLU();
  int negative = 0;
  for (int a = 0; a < n; ++a) {
    if (!(U(a, a) != 0.0)) return not_a_step(n);  // an exactly zero pivot
    if (U(a, a) < 0) ++negative;
  }
  // κ₁ exactly, from the inverse the factors give: for these small matrices cheaper
  // than Eigen's iterative estimate (which LAPACK's dgecon is), and never below it
  w.inverse = w.lu.inverse();
  const double kappa1 = norm1(w.A) * norm1(w.inverse);
  if (!std::isfinite(kappa1)) return not_a_step(n);
  w.rhs.setZero(n);
  w.rhs.head(m) = v;
  const double perm = w.lu.permutationP().determinant();
  const int sign = (negative % 2 == 0 ? 1 : -1) * (perm < 0 ? -1 : 1);
  const double cond = kappa1 * kScreen <= cond_max ? kappa1 : condition_2norm(w.A);
  return Step{w.lu.solve(w.rhs), cond, sign};
}

Step ExtendedJacobian::step(const VectorXd &x, const MatrixXd &J, const VectorXd &v) {
  augmenter_->differential(x, Dh_);
  return extended_step(J, Dh_, v, cond_max_, work_);
}

}  // namespace extjac
