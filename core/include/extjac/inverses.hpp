// Right inverses J# of the task Jacobian at one configuration, with the condition
// number of what they invert and, for the extended Jacobian, the sign of its det.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <memory>
#include <vector>

#include "extjac/task.hpp"

namespace extjac {

// J#(x) v with what the solvers check after each step (extjac.inverses.OneStep).
struct Step {
  VectorXd dx;
  double condition = 0.0;  // exact (2-norm) within a factor kScreen of cond_max, else κ₁
  int sign = 0;            // sign of det of the inverted square matrix; 0: none
};

// κ₂ ≤ m κ₁ for m × m matrices: below cond_max / kScreen the exact 1-norm condition
// number proves the 2-norm one is below cond_max too, and costs no SVD.
constexpr double kScreen = 3000.0;

double condition_2norm(const MatrixXd &A);  // σ_max / σ_min (inf where σ_min = 0)
// The same with the SVD's storage kept in svd (no allocation for a square A of the same size).
double condition_2norm(const MatrixXd &A, Eigen::JacobiSVD<MatrixXd> &svd);

// An augmenting map: its value h(x) (r) and differential Dh(x) (r × n).
class Augmenter {
 public:
  virtual ~Augmenter() = default;
  virtual int n() const = 0;
  virtual int r() const = 0;
  virtual void value(const VectorXd &x, VectorXd &h) = 0;
  virtual void differential(const VectorXd &x, MatrixXd &Dh) = 0;
  // Whether a differential may take long (it integrates): its calls honour the deadline.
  virtual bool long_running() const { return false; }
  virtual std::shared_ptr<Augmenter> clone() const = 0;  // for another thread
};

// h = F φ(x) over monomials x^e (extjac.augmenters.PolynomialAugmenter).
class Polynomial : public Augmenter {
 public:
  Polynomial(const Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> &exponents,
             const MatrixXd &coefficients);
  int n() const override { return static_cast<int>(E_.cols()); }
  int r() const override { return static_cast<int>(F_.rows()); }
  void value(const VectorXd &x, VectorXd &h) override;
  void differential(const VectorXd &x, MatrixXd &Dh) override;
  std::shared_ptr<Augmenter> clone() const override { return std::make_shared<Polynomial>(*this); }

 private:
  Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> E_;
  MatrixXd F_;
  // degree ≤ 2: Dh(x) = b + S x (S of shape r·n × n, row-major blocks)
  bool affine_ = false;
  MatrixXd b_, S_;
  VectorXd Sx_, phi_;  // S x and the monomials φ(x), kept between calls
  // the factors x_j^e of monomial k, e > 0: entries factor_start_[k] to factor_start_[k + 1]
  std::vector<int> factor_start_, factor_index_, factor_power_;
  // degree ≤ 2: monomial k is xp_[pair_[2k]] · xp_[pair_[2k + 1]], xp_ = (x, 1)
  bool quadratic_ = false;
  std::vector<int> pair_;
  VectorXd xp_;
};

// The extended step with Dh given (an augmenter the core does not hold); the
// workspace keeps its buffers from call to call.
struct ExtendedWorkspace {
  MatrixXd A, LU;  // A = [J; Dh]; P A = L U in place (unit L below the diagonal)
  RowMatrix inverse;  // A⁻¹
  Eigen::VectorXi pivot;    // the row swapped with row k at step k (≥ k)
  VectorXd rhs, inverse_pivot;  // 1 / U_kk
  Eigen::JacobiSVD<MatrixXd> svd;
  bool bounded = false;  // the last factor's condition is a bound (extended_factor_bounded)
};
Step extended_step(const MatrixXd &J, const MatrixXd &Dh, const VectorXd &v, double cond_max,
                   ExtendedWorkspace &work);
// The factorisation of A = [J; Dh] (n × n) behind extended_step, into work, and
// the condition number extended_step reports (inf where A is singular or not finite:
// then work must not solve). Allocates nothing once work has held an A of this size.
// The exact κ₁ stands for κ₂ where κ₁ · screen ≤ cond_max; screen = n also proves it
// (κ₂ ≤ n κ₁), for the price of more SVDs where κ is within n of cond_max than kScreen.
double extended_factor(const MatrixXd &J, const MatrixXd &Dh, double cond_max, ExtendedWorkspace &work,
                       double screen = kScreen);
// extended_factor, but where an O(n²) bound on κ₁ from the factors (≥ κ₁) proves
// κ₂ ≤ cond_max as κ₁ would, that bound, with no inverse formed (work.bounded):
// extended_condition gives the exact value later from the same work.
double extended_factor_bounded(const MatrixXd &J, const MatrixXd &Dh, double cond_max, ExtendedWorkspace &work,
                               double screen = kScreen);
// What extended_factor returns, from the factors already in work.
double extended_condition(ExtendedWorkspace &work, double cond_max, double screen = kScreen);
// out = A⁻¹ b with the factors of the last extended_factor (where it was finite).
void extended_solve(ExtendedWorkspace &work, const VectorXd &b, VectorXd &out);

class Inverse {
 public:
  explicit Inverse(double cond_max) : cond_max_(cond_max) {}
  virtual ~Inverse() = default;
  double cond_max() const { return cond_max_; }
  virtual Step step(const VectorXd &x, const MatrixXd &J, const VectorXd &v) = 0;
  // "kinematic" (true) if J itself is singular at x, else algorithmic
  virtual bool kinematic(const MatrixXd &J) const { return condition_2norm(J) > cond_max_; }  // NaN: algorithmic, as in Python
  virtual std::shared_ptr<Inverse> clone() const = 0;
  virtual bool long_running() const { return false; }  // see Augmenter::long_running

 protected:
  double cond_max_;
  double screened(double kappa1, const MatrixXd &A) const {
    return kappa1 * kScreen <= cond_max_ ? kappa1 : condition_2norm(A);
  }
};

// Jᵀ (J Jᵀ)⁻¹ through a QR factorisation of Jᵀ, or Jᵀ (J Jᵀ + λ² I)⁻¹ when damped.
class PseudoInverse : public Inverse {
 public:
  PseudoInverse(double cond_max, double damping) : Inverse(cond_max), damping_(damping) {}
  Step step(const VectorXd &x, const MatrixXd &J, const VectorXd &v) override;
  bool kinematic(const MatrixXd &) const override { return true; }
  std::shared_ptr<Inverse> clone() const override { return std::make_shared<PseudoInverse>(*this); }

  // step in two parts, allocating nothing once sized: factor J (m × n), returning the
  // condition number step reports (inf where J# cannot be formed: then apply must not be
  // called; screen as in extended_factor, m also proves it), then out = J# v for any
  // number of v (m) with those factors.
  double factor(const MatrixXd &J, double screen = kScreen);
  void apply(const VectorXd &v, VectorXd &out);
  // out = (I − J# J) d, the projection onto the null space of J, with the same factors.
  void null_projection(const VectorXd &d, VectorXd &out);

 private:
  double damping_;
  bool usable_ = false;  // the last factor() can apply
  MatrixXd A_, R_;  // A_: Jᵀ factorised in place (the reflectors below the diagonal)
  RowMatrix Rinv_;
  VectorXd y_, beta_, dots_;
  VectorXd diag_;
  // damped: Jᵀ, J Jᵀ + λ² I and its factors, the SVD of its condition, (J Jᵀ + λ² I)⁻¹ v
  MatrixXd Jt_, JJ_;
  Eigen::LDLT<MatrixXd> ldlt_;
  Eigen::JacobiSVD<MatrixXd> svd_;
  VectorXd w_, Jd_;
};

// The first m columns of [J; Dh]⁻¹ applied to v: the solution of [J; Dh] dx = (v, 0).
class ExtendedJacobian : public Inverse {
 public:
  ExtendedJacobian(std::shared_ptr<Augmenter> augmenter, double cond_max)
      : Inverse(cond_max), augmenter_(std::move(augmenter)) {}
  Step step(const VectorXd &x, const MatrixXd &J, const VectorXd &v) override;
  std::shared_ptr<Inverse> clone() const override {
    return std::make_shared<ExtendedJacobian>(augmenter_->clone(), cond_max_);
  }
  const std::shared_ptr<Augmenter> &augmenter() const { return augmenter_; }
  bool long_running() const override { return augmenter_->long_running(); }

 private:
  std::shared_ptr<Augmenter> augmenter_;
  MatrixXd Dh_;
  ExtendedWorkspace work_;
};

}  // namespace extjac
