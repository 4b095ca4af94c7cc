// The fixed-rate controller's tick, step for step as extjac.controller.tick.reference_tick.
#include "extjac/controller.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace extjac {

Controller::Controller(const FrameTask &task, DesignKind kind, const std::shared_ptr<Augmenter> &augmenter,
                       const TickOptions &options)
    : task_(task), kind_(kind), o_(options),
      pinv_(options.cond_max, kind == DesignKind::Pinv ? options.damping : 0.0) {
  const int n = task_.n(), m = task_.m();
  if (kind_ == DesignKind::Extended) {
    if (!augmenter) throw std::invalid_argument("an extended Jacobian controller needs its augmenter");
    if (augmenter->n() != n || augmenter->r() != n - m)
      throw std::invalid_argument("the augmenter has n = " + std::to_string(augmenter->n()) + ", r = " +
                                  std::to_string(augmenter->r()) + "; the task needs n = " + std::to_string(n) +
                                  ", r = " + std::to_string(n - m));
    augmenter_ = augmenter->clone();
  }
  if (o_.max_iterations < 1) throw std::invalid_argument("max_iterations must be at least 1");
  x_ = VectorXd::Zero(n);
  anchor_ = VectorXd::Zero(anchor_size());
  const int rows = kind_ == DesignKind::Pinv ? m : kind_ == DesignKind::Extended ? n : m + n;
  F_ = VectorXd::Zero(rows);
}

int Controller::anchor_size() const {
  if (kind_ == DesignKind::Extended) return task_.n() - task_.m();
  return kind_ == DesignKind::Posture ? task_.n() : 0;
}

const TickStats &Controller::last() {
  if (condition_pending_) {
    last_.condition = extended_condition(reported_, o_.cond_max, task_.n());
    condition_pending_ = false;
  }
  return last_;
}

void Controller::reset(const VectorXd &x, const VectorXd &anchor, long tick) {
  if (x.size() != n() || anchor.size() != anchor_size())
    throw std::invalid_argument("reset: x must have n values and the anchor those of the design");
  if (!x.allFinite() || !anchor.allFinite()) throw std::invalid_argument("reset: x and the anchor must be finite");
  x_ = x;
  anchor_ = anchor;
  ticks_ = tick;
  last_ = TickStats();
  condition_pending_ = false;
  fresh_ = false;  // the next tick evaluates at this x
  lagged_ = false;  // and factors its rows there
}

bool Controller::measure(const Eigen::Ref<const VectorXd> &y, bool moved, bool rows, TickFailure &failure) {
  bool ok;
  if (rows) {
    ok = moved || !task_.has_jacobian() ? task_.value_and_jacobian(xw_, y.data(), k_, J_, sing_)
                                        : task_.value_and_jacobian_again(y.data(), k_, J_, sing_);
  } else {
    ok = moved ? task_.value(xw_, y.data(), k_, sing_) : task_.value_again(y.data(), k_, sing_);
  }
  if (!ok) {
    failure.kind = TickFailure::Chart;
    failure.sing = sing_;
    return false;
  }
  rows_fresh_ = rows;
  if (moved) {
    factored_here_ = false;  // a new iterate: Dh and the factors are those of another x
    dh_fresh_ = false;
    if (kind_ == DesignKind::Extended) augmenter_->value(xw_, h_);
  }
  const int m = task_.m();
  e_ = k_ - y;
  F_.head(m) = e_;
  if (kind_ == DesignKind::Extended) {
    F_.tail(h_.size()) = h_ - anchor_;
  } else if (kind_ == DesignKind::Posture) {
    factor();  // the posture rows' residual is a projection with J's factors
    d_ = pull_ - xw_;
    if (std::isfinite(cond_)) {
      pinv_.null_projection(d_, null_);  // N (p − x)
    } else {
      null_ = d_;  // J lost rank (the reference's J# = 0, N = I): the tick raises before it moves
    }
    F_.tail(null_.size()) = null_;
  }
  residual_ = F_.cwiseAbs().maxCoeff<Eigen::PropagateNaN>();
  return true;
}

void Controller::factor() {
  if (kind_ == DesignKind::Extended && !dh_fresh_) {
    augmenter_->differential(xw_, Dh_);
    dh_fresh_ = true;
  }
  // the same rows again at the same x (the branch of the angles changes none of their
  // bits): their factors and condition are those already at hand
  if (factored_here_ && J_ == Jf_) return;
  // κ₁ stands for κ₂ where it proves κ₂ ≤ cond_max (κ₂ ≤ size · κ₁): the verdict is the
  // reference's, and an SVD is taken only near the limit (a Panda pose in ZXZ angles
  // has κ ≈ 1e5, above the core's general screen)
  const double n = task_.n(), m = task_.m();
  cond_ = kind_ == DesignKind::Extended ? extended_factor_bounded(J_, Dh_, o_.cond_max, ext_, n)
                                         : pinv_.factor(J_, m);
  Jf_ = J_;
  factored_here_ = true;
}

void Controller::update() {
  // x + Δx as the reference adds it: x − s equals x + (−s) exactly
  if (kind_ == DesignKind::Extended) {
    extended_solve(ext_, F_, dx_);
    xw_ -= dx_;
    return;
  }
  pinv_.apply(e_, dx_);
  if (kind_ == DesignKind::Pinv) {
    xw_ -= dx_;
  } else {
    xw_ += null_ - dx_;
  }
}

bool Controller::singular(TickFailure &failure) {
  if (cond_ <= o_.cond_max) return false;
  // an extended design's singularity is algorithmic where J itself is regular
  const bool regular = kind_ == DesignKind::Extended && condition_2norm(J_) <= o_.cond_max;
  failure.kind = regular ? TickFailure::Algorithmic : TickFailure::Kinematic;
  failure.condition = cond_;
  failure.x = xw_;
  return true;
}

bool Controller::tick(const Eigen::Ref<const VectorXd> &y, TickFailure &failure) {
  failure.kind = TickFailure::None;
  // The first update reuses the factors of the last tick's last update where they are at
  // hand (the reference's `rows`): its iterate is within a tick's motion of x, and the
  // next update, exact, makes up for the difference. After an exact update the tick
  // expects to have converged and measures the residual alone (no Jacobian).
  const bool lag = lagged_;
  lagged_ = false;  // a tick that fails drops them
  bool moved = !fresh_, rows = !lag, lagging = lag;
  fresh_ = false;  // from here on the evaluation moves off x_ until the tick is done
  xw_ = x_;
  if (kind_ == DesignKind::Posture) pull_ = x_ + o_.gain * (anchor_ - x_);
  int iterations = 0;
  double inverted = 0.0;  // the condition of the matrix of the last update
  while (true) {
    if (!measure(y, moved, rows || kind_ == DesignKind::Posture, failure)) return false;
    if (residual_ <= o_.tolerance || iterations == o_.max_iterations) break;
    if (lagging) {
      lagging = false;  // checked against cond_max when they were made
    } else {
      if (!rows_fresh_ && !measure(y, false, true, failure)) return false;  // the rows here after all
      factor();
      if (singular(failure)) return false;
    }
    inverted = cond_;
    update();
    ++iterations;
    moved = true;
    rows = lag && iterations == 1;
  }
  if (iterations == 0 && !lag) factor();  // the condition reported: of the rows at x itself
  const int m = task_.m(), p = std::min(3, m);
  const double position = e_.head(p).norm(), orientation = e_.tail(m - p).norm();
  const double tol = o_.tracking_tolerance;
  if (!(position <= tol && orientation <= tol && xw_.allFinite())) {
    failure.kind = TickFailure::Tracking;
    failure.tick = ticks_ + 1;
    failure.residual = residual_;
    failure.iterations = iterations;
    return false;
  }
  x_.swap(xw_);
  ++ticks_;
  last_ = TickStats{iterations, residual_, position, orientation, iterations > 0 ? inverted : cond_};
  // a bound stood for the condition: its exact value from a copy of these factors, when asked
  condition_pending_ = kind_ == DesignKind::Extended && ext_.bounded;
  if (condition_pending_) {
    reported_.A = ext_.A;
    reported_.LU = ext_.LU;
    reported_.pivot = ext_.pivot;
    reported_.inverse_pivot = ext_.inverse_pivot;
  }
  fresh_ = true;  // the last evaluation was at the x this tick ends at
  lagged_ = kind_ != DesignKind::Posture && cond_ <= o_.cond_max;
  return true;
}

}  // namespace extjac
