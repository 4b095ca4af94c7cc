// The fixed-rate controller's tick (extjac.controller.tick, its numpy reference): Newton
// on the design's system F(x) = 0 for each target y, warm-started from the last tick.
//
//   pinv:     F = e = k(x) − y,                     Δx = −J# e
//   extended: F = (e, h(x) − h₀),                   Δx = −[J; Dh]⁻¹ F
//   posture:  F = (e, N (p − x)), N = I − J# J,     Δx = −J# e + N (p − x),
//             p = x_k + α (x₀ − x_k) fixed for the tick
//
// until max |F| ≤ tolerance or after max_iterations updates, the first update with the
// matrix of the last tick's last update (pinv, extended). A tick that fails leaves the
// state as it was.
#pragma once

#include <memory>

#include "extjac/inverses.hpp"
#include "extjac/task.hpp"

namespace extjac {

enum class DesignKind { Pinv, Extended, Posture };

struct TickOptions {
  double damping = 0.0;  // pinv: λ of damped least squares (0: the plain pseudo-inverse)
  double gain = 1.0;     // posture: α, the fraction of x₀ − x_k pulled a tick
  double tolerance = 1e-12;
  int max_iterations = 10;
  double tracking_tolerance = 1e-6;
  double cond_max = 1e8;
};

// What one tick did (extjac.controller.Tick but x, which is the state's).
struct TickStats {
  int iterations = -1;  // -1: no tick since the last reset
  // condition: of the last rows the tick inverted (of those at x where it took no update)
  double residual = 0.0, position_error = 0.0, orientation_error = 0.0, condition = 0.0;
};

// Why a tick failed; the bindings build the Python error from it.
struct TickFailure {
  enum Kind { None, Kinematic, Algorithmic, Chart, Tracking } kind = None;
  double condition = 0.0;  // a singularity: the condition number at the iterate x
  VectorXd x;
  ChartSingular sing;      // a chart singularity
  long tick = 0;           // tracking: the tick (1-based), where Newton stopped
  double residual = 0.0;
  int iterations = 0;
};

class Controller {
 public:
  // The task and augmenter are copied (their own Pinocchio data and buffers); the
  // augmenter is that of an extended design (nullptr otherwise).
  Controller(const FrameTask &task, DesignKind kind, const std::shared_ptr<Augmenter> &augmenter,
             const TickOptions &options);

  int n() const { return task_.n(); }
  int m() const { return task_.m(); }
  int anchor_size() const;  // r (extended), n (posture) or 0 (pinv)
  DesignKind kind() const { return kind_; }
  const TickOptions &options() const { return o_; }
  const FrameTask &task() const { return task_; }
  bool long_running() const { return augmenter_ && augmenter_->long_running(); }

  void reset(const VectorXd &x, const VectorXd &anchor, long tick);
  // One tick to y (m finite values): true with the state advanced, or false with
  // failure filled and the state unchanged. Allocates nothing once it has run.
  // Throws what the augmenter throws (e.g. SingularForms), the state unchanged too.
  bool tick(const Eigen::Ref<const VectorXd> &y, TickFailure &failure);

  const VectorXd &x() const { return x_; }
  const VectorXd &anchor() const { return anchor_; }
  long ticks() const { return ticks_; }
  // What the last tick did (its condition computed here where a bound stood for it).
  const TickStats &last();

 private:
  FrameTask task_;
  DesignKind kind_;
  std::shared_ptr<Augmenter> augmenter_;
  TickOptions o_;
  PseudoInverse pinv_;
  ExtendedWorkspace ext_, reported_;  // reported_: the last tick's factors, for its condition
  bool condition_pending_ = false;

  VectorXd x_, anchor_;  // the state
  long ticks_ = 0;
  TickStats last_;
  // The last evaluation (task_'s kinematics, h_) is at x_, where the last tick ended:
  // the next tick starts from it (only the chart's ref, its y, changes).
  bool fresh_ = false;
  // The factors at hand (pinv_ or ext_, cond_ ≤ cond_max) are those of the last tick's
  // last update: the next tick's first update reuses them.
  bool lagged_ = false;

  // The evaluation at the iterate xw_: k_, e_, F_, h_; the rows J_ there once
  // rows_fresh_, Dh_ once dh_fresh_; the factors at hand (of the rows Jf_, at xw_ when
  // factored_here_) and the condition cond_ of the last rows factored (inf where the
  // factors cannot solve).
  VectorXd xw_, k_, e_, F_, h_, pull_, d_, null_, dx_;
  MatrixXd J_, Dh_, Jf_;
  bool rows_fresh_ = false, factored_here_ = false, dh_fresh_ = false;
  double cond_ = 0.0, residual_ = 0.0;
  ChartSingular sing_;
  // F at xw_ for y, with the rows J_ where rows; moved: xw_ is not where the last
  // kinematics were.
  bool measure(const Eigen::Ref<const VectorXd> &y, bool moved, bool rows, TickFailure &failure);
  void factor();
  void update();
  bool singular(TickFailure &failure);
};

}  // namespace extjac
