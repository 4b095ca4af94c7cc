// Right inverses J# of the task Jacobian at one configuration, with the condition
// number of what they invert and, for the extended Jacobian, the sign of its det.
#pragma once

#include <Eigen/LU>
#include <Eigen/QR>
#include <memory>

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

// An augmenting map's differential Dh(x), r × n.
class Augmenter {
 public:
  virtual ~Augmenter() = default;
  virtual int n() const = 0;
  virtual int r() const = 0;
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
  void differential(const VectorXd &x, MatrixXd &Dh) override;
  VectorXd value(const VectorXd &x) const;
  std::shared_ptr<Augmenter> clone() const override { return std::make_shared<Polynomial>(*this); }

 private:
  Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> E_;
  MatrixXd F_;
  // degree ≤ 2: Dh(x) = b + S x (S of shape r·n × n, row-major blocks)
  bool affine_ = false;
  MatrixXd b_, S_;
  VectorXd Sx_;  // S x, kept between calls
};

// The extended step with Dh given (an augmenter the core does not hold); the
// workspace keeps its buffers from call to call.
struct ExtendedWorkspace {
  MatrixXd A, inverse;
  VectorXd rhs;
  Eigen::PartialPivLU<MatrixXd> lu;
};
Step extended_step(const MatrixXd &J, const MatrixXd &Dh, const VectorXd &v, double cond_max,
                   ExtendedWorkspace &work);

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

 private:
  double damping_;
  MatrixXd A_, R_, Rinv_;  // A_: Jᵀ factorised in place (the reflectors below the diagonal)
  VectorXd y_, beta_;
  VectorXd diag_;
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
