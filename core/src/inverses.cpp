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

// max_j Σ_i |A_ij| in plain loops (NaN if A holds one)
double norm1(const MatrixXd &A) {
  double best = 0.0;
  for (Eigen::Index j = 0; j < A.cols(); ++j) {
    const double *c = A.data() + j * A.rows();
    double sum = 0.0;
    for (Eigen::Index i = 0; i < A.rows(); ++i) sum += std::abs(c[i]);
    if (std::isnan(sum)) return sum;
    best = sum > best ? sum : best;
  }
  return best;
}

// the same of a row-major matrix
double norm1(const RowMatrix &A) {
  double best = 0.0;
  for (Eigen::Index j = 0; j < A.cols(); ++j) {
    double sum = 0.0;
    for (Eigen::Index i = 0; i < A.rows(); ++i) sum += std::abs(A(i, j));
    if (std::isnan(sum)) return sum;
    best = sum > best ? sum : best;
  }
  return best;
}

// u ← (I − β v vᵀ) u on the entries j..n−1 (a Householder reflector)
void reflect(double beta, const double *v, double *u, int j, int n) {
  double dot = 0.0;
  for (int i = j; i < n; ++i) dot += v[i] * u[i];
  const double s = beta * dot;
  for (int i = j; i < n; ++i) u[i] -= s * v[i];
}

// The LU kernels of an n × n A = [J; Dh], in plain loops: n = N known at compile time
// (7, a redundant arm's: the loops unrolled) or N = 0 (any n).
template <int N>
struct LUKernels {
  // A from J (m × n) and Dh, then P A = L U by Gaussian elimination with partial
  // pivoting (LAPACK's dgetf2): false where A is not finite or a pivot is exactly zero
  static bool factor(const MatrixXd &J, const MatrixXd &Dh, ExtendedWorkspace &w, int size) {
    const int n = N > 0 ? N : size, m = static_cast<int>(J.rows());
    w.A.resize(n, n);
    w.LU.resize(n, n);
    w.pivot.resize(n);
    w.inverse_pivot.resize(n);
    double *A = w.A.data(), *a = w.LU.data();
    bool finite = true;
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < m; ++i) A[i + j * n] = J(i, j);
      for (int i = m; i < n; ++i) A[i + j * n] = Dh(i - m, j);
      for (int i = 0; i < n; ++i) finite = finite && std::isfinite(A[i + j * n]);
    }
    if (!finite) return false;
    std::copy(A, A + n * n, a);
    for (int k = 0; k < n; ++k) {
      double *ck = a + k * n;
      int p = k;
      for (int i = k + 1; i < n; ++i)
        if (std::abs(ck[i]) > std::abs(ck[p])) p = i;
      w.pivot[k] = p;
      if (!(ck[p] != 0.0)) return false;
      if (p != k)
        for (int j = 0; j < n; ++j) std::swap(a[k + j * n], a[p + j * n]);
      const double r = 1.0 / ck[k];
      w.inverse_pivot[k] = r;
      for (int i = k + 1; i < n; ++i) ck[i] *= r;
      for (int j = k + 1; j < n; ++j) {
        double *cj = a + j * n;
        const double akj = cj[k];
        for (int i = k + 1; i < n; ++i) cj[i] -= ck[i] * akj;
      }
    }
    return true;
  }

  // A⁻¹ = U⁻¹ L⁻¹ P into w.inverse (row-major), by whole rows: the n columns of the
  // identity solved together, each update a row of n independent operations
  static void inverse(ExtendedWorkspace &w, int size) {
    const int n = N > 0 ? N : size;
    const double *a = w.LU.data();
    w.inverse.setIdentity(n, n);
    double *X = w.inverse.data();  // row i at X + i n
    for (int k = 0; k < n; ++k)
      if (w.pivot[k] != k) std::swap_ranges(X + k * n, X + (k + 1) * n, X + w.pivot[k] * n);
    for (int k = 0; k < n; ++k) {
      for (int i = k + 1; i < n; ++i) {
        const double l = a[i + k * n];
        for (int c = 0; c < n; ++c) X[i * n + c] -= l * X[k * n + c];
      }
    }
    for (int k = n - 1; k >= 0; --k) {
      const double r = w.inverse_pivot[k];
      for (int c = 0; c < n; ++c) X[k * n + c] *= r;
      for (int i = 0; i < k; ++i) {
        const double u = a[i + k * n];
        for (int c = 0; c < n; ++c) X[i * n + c] -= u * X[k * n + c];
      }
    }
  }

  // An upper bound on ‖A⁻¹‖₁ from the factors alone, in O(n²): |T⁻¹| ≤ M(T)⁻¹ entrywise
  // for a triangular T and its comparison matrix M(T) (|t_ii| on the diagonal, −|t_ij|
  // off it), whose inverse is ≥ 0, so ‖T⁻¹‖₁ ≤ ‖M(T)⁻¹‖₁ = max_j z_j with M(T)ᵀ z = e;
  // and ‖A⁻¹‖₁ ≤ ‖U⁻¹‖₁ ‖L⁻¹‖₁ (P is a permutation). Column-oriented, as solve.
  static double inverse_norm1_bound(ExtendedWorkspace &w, int size) {
    const int n = N > 0 ? N : size;
    const double *a = w.LU.data();
    double *z = w.rhs.data();
    double upper = 0.0, lower = 0.0;
    for (int j = 0; j < n; ++j) z[j] = 1.0;
    for (int k = 0; k < n; ++k) {  // M(U)ᵀ z = e: z_k final, then its share of the later rows
      z[k] *= std::abs(w.inverse_pivot[k]);
      upper = std::max(upper, z[k]);
      for (int j = k + 1; j < n; ++j) z[j] += std::abs(a[k + j * n]) * z[k];
    }
    for (int j = 0; j < n; ++j) z[j] = 1.0;
    for (int k = n - 1; k >= 0; --k) {  // M(L)ᵀ z = e, L unit lower: backward
      lower = std::max(lower, z[k]);
      for (int j = 0; j < k; ++j) z[j] += std::abs(a[k + j * n]) * z[k];
    }
    return upper * lower;
  }

  // b ← A⁻¹ b = U⁻¹ L⁻¹ P b
  static void solve(const ExtendedWorkspace &w, double *b, int size) {
    const int n = N > 0 ? N : size;
    const double *a = w.LU.data();
    for (int k = 0; k < n; ++k) std::swap(b[k], b[w.pivot[k]]);
    for (int k = 0; k < n; ++k) {  // column-oriented: b_i −= L_ik b_k for i > k
      const double bk = b[k];
      for (int i = k + 1; i < n; ++i) b[i] -= a[i + k * n] * bk;
    }
    for (int k = n - 1; k >= 0; --k) {
      b[k] *= w.inverse_pivot[k];
      const double bk = b[k];
      for (int i = 0; i < k; ++i) b[i] -= a[i + k * n] * bk;
    }
  }
};

bool lu_factor(const MatrixXd &J, const MatrixXd &Dh, ExtendedWorkspace &w) {
  const int n = static_cast<int>(J.cols());
  return n == 7 ? LUKernels<7>::factor(J, Dh, w, n) : LUKernels<0>::factor(J, Dh, w, n);
}

void lu_inverse(ExtendedWorkspace &w) {
  const int n = static_cast<int>(w.LU.rows());
  n == 7 ? LUKernels<7>::inverse(w, n) : LUKernels<0>::inverse(w, n);
}

double lu_inverse_norm1_bound(ExtendedWorkspace &w) {
  const int n = static_cast<int>(w.LU.rows());
  w.rhs.resize(n);
  return n == 7 ? LUKernels<7>::inverse_norm1_bound(w, n) : LUKernels<0>::inverse_norm1_bound(w, n);
}

void lu_solve(const ExtendedWorkspace &w, double *b) {
  const int n = static_cast<int>(w.LU.rows());
  n == 7 ? LUKernels<7>::solve(w, b, n) : LUKernels<0>::solve(w, b, n);
}
}  // namespace

double condition_2norm(const MatrixXd &A) {
  Eigen::JacobiSVD<MatrixXd> svd;
  return condition_2norm(A, svd);
}

double condition_2norm(const MatrixXd &A, Eigen::JacobiSVD<MatrixXd> &svd) {
  svd.compute(A);
  const Eigen::VectorXd &s = svd.singularValues();
  const double smin = s[s.size() - 1];
  return smin > 0 ? s[0] / smin : kInf;
}

Step PseudoInverse::step(const VectorXd &, const MatrixXd &J, const VectorXd &v) {
  const double cond = factor(J);
  if (!usable_) return not_a_step(static_cast<int>(J.cols()));
  apply(v, y_);
  return Step{y_, cond, 0};
}

double PseudoInverse::factor(const MatrixXd &J, double screen) {
  const int m = static_cast<int>(J.rows()), n = static_cast<int>(J.cols());
  usable_ = false;
  if (damping_ > 0) {
    // damped least squares: the condition is that of J Jᵀ + λ² I, square-rooted (exact)
    Jt_ = J.transpose();
    JJ_.noalias() = J * Jt_;
    JJ_.diagonal().array() += damping_ * damping_;
    ldlt_.compute(JJ_);
    const double cond = std::sqrt(condition_2norm(JJ_, svd_));
    usable_ = ldlt_.info() == Eigen::Success && std::isfinite(cond);
    return usable_ ? cond : kInf;
  }
  // Jᵀ = Q R, J^{P#} v = Q R^{-T} v: forming J Jᵀ would square the condition number.
  // Householder QR by hand, in plain loops over the columns: Eigen's HouseholderQR,
  // and even its dynamic-size blocks, cost several times more on these small matrices
  // than the arithmetic itself.
  A_ = J.transpose();
  beta_.resize(m);
  diag_.resize(m);
  for (int j = 0; j < m; ++j) {
    double *v = A_.data() + std::ptrdiff_t(j) * n;  // column j of Jᵀ, its entries j..n−1
    double squares = 0.0;
    for (int i = j; i < n; ++i) squares += v[i] * v[i];
    const double norm = std::sqrt(squares);
    if (!(norm > 0) || !std::isfinite(norm)) return kInf;  // a zero column: R_jj = 0
    const double alpha = v[j] > 0 ? -norm : norm;
    v[j] -= alpha;  // the column below the diagonal now holds the reflector v_j
    beta_[j] = 1.0 / (norm * (norm + std::abs(v[j] + alpha)));  // 2 / vᵀv, as vᵀv = 2‖x‖(‖x‖ + |x_0|)
    // the reflector on the later columns, their dot products taken together (each its own sum)
    dots_.setZero(m);
    for (int i = j; i < n; ++i)
      for (int c = j + 1; c < m; ++c) dots_[c] += v[i] * A_(i, c);
    for (int c = j + 1; c < m; ++c) {
      double *u = A_.data() + std::ptrdiff_t(c) * n;
      const double s = beta_[j] * dots_[c];
      for (int i = j; i < n; ++i) u[i] -= s * v[i];
    }
    diag_[j] = alpha;
  }
  // R: diag_ on the diagonal, A_ above it; R⁻¹ by back substitution on the rows of I
  R_.setZero(m, m);
  for (int j = 0; j < m; ++j) {
    R_(j, j) = diag_[j];
    for (int r = 0; r < j; ++r) R_(r, j) = A_(r, j);
  }
  Rinv_.setIdentity(m, m);
  for (int k = m - 1; k >= 0; --k) {
    Rinv_.row(k) /= R_(k, k);
    for (int i = 0; i < k; ++i) Rinv_.row(i) -= R_(i, k) * Rinv_.row(k);
  }
  const double kappa1 = norm1(R_) * norm1(Rinv_);
  if (!std::isfinite(kappa1)) return kInf;
  usable_ = true;
  // κ₂(R) = κ₂(J): the exact one where κ₁ does not prove it below cond_max
  return kappa1 * screen <= cond_max_ ? kappa1 : condition_2norm(J, svd_);
}

void PseudoInverse::apply(const VectorXd &v, VectorXd &out) {
  if (damping_ > 0) {
    w_ = ldlt_.solve(v);
    out.noalias() = Jt_ * w_;
    return;
  }
  const int m = static_cast<int>(A_.cols()), n = static_cast<int>(A_.rows());
  out.setZero(n);
  for (int i = 0; i < m; ++i) {  // Rᵀ z = v (lower triangular), z into out's head
    double sum = v[i];
    for (int k = 0; k < i; ++k) sum -= R_(k, i) * out[k];
    out[i] = sum / R_(i, i);
  }
  for (int j = m - 1; j >= 0; --j) reflect(beta_[j], A_.data() + std::ptrdiff_t(j) * n, out.data(), j, n);  // out ← H_0 ⋯ H_{m−1} out
}

void PseudoInverse::null_projection(const VectorXd &d, VectorXd &out) {
  const int m = static_cast<int>(A_.cols()), n = static_cast<int>(A_.rows());
  if (damping_ > 0) {  // d − J# J d
    Jd_.noalias() = Jt_.transpose() * d;
    apply(Jd_, out);
    out = d - out;
    return;
  }
  // I − J# J = I − Q Qᵀ = Q diag(0, I) Qᵀ with Q = H_0 ⋯ H_{m−1}
  out = d;
  for (int j = 0; j < m; ++j) reflect(beta_[j], A_.data() + std::ptrdiff_t(j) * n, out.data(), j, n);
  out.head(m).setZero();
  for (int j = m - 1; j >= 0; --j) reflect(beta_[j], A_.data() + std::ptrdiff_t(j) * n, out.data(), j, n);
}

namespace {
// κ₁ of the factored A from the inverse its factors give (exact: for these small
// matrices cheaper than Eigen's iterative estimate, which LAPACK's dgecon is, and never
// below it), or κ₂ by an SVD where κ₁ does not prove κ₂ ≤ cond_max; false where κ₁ is
// not finite
bool exact_condition(ExtendedWorkspace &w, double cond_max, double screen, double &cond) {
  lu_inverse(w);
  const double kappa1 = norm1(w.A) * norm1(w.inverse);
  if (!std::isfinite(kappa1)) return false;
  cond = kappa1 * screen <= cond_max ? kappa1 : condition_2norm(w.A, w.svd);
  return true;
}

// extended_factor (bounded: the bound where it proves κ₂ ≤ cond_max), and whether work
// may solve (A finite, no zero pivot, κ₁ finite)
double factor_extended(const MatrixXd &J, const MatrixXd &Dh, double cond_max, ExtendedWorkspace &w,
                       double screen, bool bounded, bool &usable) {
  usable = false;
  w.bounded = false;
  if (!lu_factor(J, Dh, w)) return kInf;  // not finite, or an exactly zero pivot
  if (bounded) {
    const double bound = norm1(w.A) * lu_inverse_norm1_bound(w);  // ≥ κ₁
    if (std::isfinite(bound) && bound * screen <= cond_max) {
      usable = w.bounded = true;
      return bound;
    }
  }
  double cond = kInf;
  usable = exact_condition(w, cond_max, screen, cond);
  return cond;
}
}  // namespace

double extended_factor(const MatrixXd &J, const MatrixXd &Dh, double cond_max, ExtendedWorkspace &w,
                       double screen) {
  bool usable;
  return factor_extended(J, Dh, cond_max, w, screen, false, usable);
}

double extended_factor_bounded(const MatrixXd &J, const MatrixXd &Dh, double cond_max, ExtendedWorkspace &w,
                               double screen) {
  bool usable;
  return factor_extended(J, Dh, cond_max, w, screen, true, usable);
}

double extended_condition(ExtendedWorkspace &w, double cond_max, double screen) {
  double cond = kInf;
  return exact_condition(w, cond_max, screen, cond) ? cond : kInf;
}

void extended_solve(ExtendedWorkspace &w, const VectorXd &b, VectorXd &out) {
  out = b;
  lu_solve(w, out.data());
}

Step extended_step(const MatrixXd &J, const MatrixXd &Dh, const VectorXd &v, double cond_max,
                   ExtendedWorkspace &w) {
  const int m = static_cast<int>(J.rows()), n = static_cast<int>(J.cols());
  bool usable;
  const double cond = factor_extended(J, Dh, cond_max, w, kScreen, false, usable);
  if (!usable) return not_a_step(n);
  // sign of det A = det P · Π U_kk: a swap at each step where the pivot row moved
  int flips = 0;
  for (int k = 0; k < n; ++k) flips += (w.LU(k, k) < 0) + (w.pivot[k] != k);
  w.rhs.setZero(n);
  w.rhs.head(m) = v;
  lu_solve(w, w.rhs.data());
  return Step{w.rhs, cond, flips % 2 == 0 ? 1 : -1};
}

Step ExtendedJacobian::step(const VectorXd &x, const MatrixXd &J, const VectorXd &v) {
  augmenter_->differential(x, Dh_);
  return extended_step(J, Dh_, v, cond_max_, work_);
}

}  // namespace extjac
