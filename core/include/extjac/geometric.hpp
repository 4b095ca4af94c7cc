// The geometric design's characteristic equation (extjac.augmenters.geometric, RK4):
// h(y, z) = z(0) on dz/dt = −ω(Φ_t(y, z))·X̃(y), z(1) = x_k, with ω from the
// chart-free Jacobian normalised on the leaf coordinate k (extjac.codistribution).
#pragma once

#include <Eigen/LU>
#include <exception>
#include <limits>
#include <memory>

#include "extjac/inverses.hpp"
#include "extjac/task.hpp"

namespace extjac {

// ω is singular or not finite at a stage point: Python raises the CodistributionError
// of TaskCodistribution.check naming that point.
struct SingularForms : std::exception {
  VectorXd point, omega;
  int leaf = 0;
  double singular_tol = 0.0;
  const char *what() const noexcept override { return "omega cannot be normalised on the leaf coordinate"; }
};

// A deadline (time.monotonic seconds) passed during the integration: Python raises OutOfTime.
struct DeadlinePassed : std::exception {
  const char *what() const noexcept override {
    return "the integration of the characteristic equation passed its deadline";
  }
};

struct GeometricOptions {
  int leaf = 0;            // k, 0-based
  VectorXd zero_leaf;      // c, its leaf entry 0
  int steps = 16;          // RK4 steps from t = 1 to t = 0
  bool sensitivity = false;  // Dh by the variational equation, else central differences of h
  double fd_step = 1e-5;   // step of the central differences (rad)
  double singular_tol = 1e-9;  // leaf |det| = 1/‖ω‖ below which ω counts as singular
};

class Geometric : public Augmenter {
 public:
  bool long_running() const override { return true; }
  Geometric(const FrameTask &task, const GeometricOptions &options);
  Geometric(const Geometric &other) = default;  // the FrameTask copy has fresh Pinocchio data

  int n() const override { return task_.n(); }
  int r() const override { return 1; }
  // h(x) (1 value) and Dh(x) (1 × n), as values and differentials of the one column x;
  // throw SingularForms (or DeadlinePassed past the deadline).
  void value(const VectorXd &x, VectorXd &h) override;
  void differential(const VectorXd &x, MatrixXd &Dh) override;
  std::shared_ptr<Augmenter> clone() const override { return std::make_shared<Geometric>(*this); }

  // h at the columns of X (n × B), all integrated in lockstep like the Python batch.
  VectorXd values(const MatrixXd &X);
  // Dh at the columns of X (n × N), row a = Dh(x_a).
  MatrixXd differentials(const MatrixXd &X);
  // The RK4 of the state U (1 row, or 1 + n rows (z, s) with the sensitivity), one
  // column per column of X, from t = 1 to t = 0: U(0, :) = h, U(1:, :) = Dhᵀ.
  void integrate(const MatrixXd &X, bool sensitivity, MatrixXd &U);
  const GeometricOptions &options() const { return o_; }
  // Seconds of the monotonic clock (Python's time.monotonic) after which a batch gives up.
  void set_deadline(double seconds) { deadline_ = seconds; }

 private:
  FrameTask task_;
  GeometricOptions o_;
  double deadline_ = std::numeric_limits<double>::infinity();
  // scratch, kept between calls
  MatrixXd J6_, Jv_, dJv_, dJu_, JO_;
  Eigen::PartialPivLU<MatrixXd> lu_;
  VectorXd p_, w_, rhs_, sol_, lambda_, XO_, uv_, wX_, saved_p_, saved_w_;
  MatrixXd Xt_, K1_, K2_, K3_, K4_, Y_;  // integrate's
  MatrixXd X1_, U1_;                     // value's and differential's one column
  Eigen::Vector3d position_;
  Matrix3 rotation_;
  // every joint revolute or prismatic: ∂J from J alone (screw_contraction), else
  // FrameTask::jacobian_derivative (a second Pinocchio pass)
  bool screw_joints_ = false;

  // ω at p_ into w_, unchecked (non-finite where J_O is singular); J6_ and lu_ stay set.
  void omega();
  // dJu_ = Σ_j ∂J_{:,j}/∂x_l ω_j (spatial rows × n) at p_, after omega().
  void contraction();
  // Σ_j X̃_j ∂ω_j/∂x_l into wX_ by central differences of ω (step 1e-6, as the Python
  // reference): where J_O is nearly singular but ω is finite (0/0 resolved), the
  // analytic form −λᵀ(∂J/∂x_l)ω multiplies a huge λ by a vanishing factor.
  void forms_derivative_by_differences(const Eigen::Ref<const VectorXd> &Xt);
  bool ill_conditioned() const;  // J_O at p_ close to singular (its LU's pivots)
  // d U / dt at t for every column; throws SingularForms at the worst singular point.
  void rhs(double t, const MatrixXd &X, const MatrixXd &Xt, const MatrixXd &U, bool sensitivity, MatrixXd &dU);
  MatrixXd fd_differentials(const MatrixXd &X);
};

}  // namespace extjac
