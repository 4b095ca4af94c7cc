// Eq. 2 integrated in the core: scipy's DOP853 (same tableau, error norm and step-size
// control) on the state z = (x, ∫‖dx/dθ‖² dθ), right-hand side
//   dz/dθ = (dx, ‖dx‖²),  dx = J#(x) (dy_d/dθ − γ (k(x) − y_d(θ))),
// with the path y_d in the core (ConstantTarget, CirclePath). It runs the accepted steps
// of extjac.solver.continuous._integrate and stops short of anything that needs the
// Python side (an event): the steps it returns are those Python would have taken.
#pragma once

#include <vector>

#include "extjac/inverses.hpp"

namespace extjac {

// y_d(θ) and dy_d/dθ of extjac.paths.ConstantTarget (circle false) or CirclePath:
// y_d = start + R (cos φ − 1) u + R sin φ v on the position, φ = 2π θ / period.
struct TrackPath {
  bool circle = false;
  VectorXd start;
  double radius = 0.0, period = 1.0;
  Eigen::Vector3d u = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
  void at(double theta, VectorXd &y, VectorXd &dy) const;
};

// Why a tracking run returned.
enum TrackStop : int {
  kTrackReached = 0,   // θ = t_bound
  kTrackSteps = 1,     // max_steps accepted steps
  kTrackDeadline = 2,  // the wall-clock deadline passed (the step under way abandoned)
  kTrackEvent = 3,     // the next step needs the Python side: a chart singularity, a non-finite value,
                       // a rejected non-finite trial, a step too small, the condition past cond_max at
                       // the step's end or a change of sign of det there
};

struct TrackOptions {
  double t_bound = 1.0, rtol = 1e-3;
  VectorXd atol;  // one per state component (n + 1)
  long max_steps = 0;
  double seconds = 0.0;  // wall-clock time left (s)
};

// The state between two steps: scipy's RungeKutta (t, y, f, h_abs).
struct TrackState {
  double t = 0.0, h_abs = 0.0;
  VectorXd y, f;
};

// The accepted steps, row by row: θ at both ends, z at the start, f = dz/dθ at the end,
// and the 7 rows of Dop853DenseOutput's F (flattened, row-major 7 × (n + 1)).
struct Tracking {
  std::vector<double> t_old, t;
  RowMatrix y_old, f, F;
  long steps = 0, evaluations = 0;
  TrackState end;
  int stop = kTrackReached;
};

Tracking track(FrameTask &task, Inverse &inverse, const TrackPath &path, double gamma, const TrackState &start,
               const TrackOptions &options);

// dx/dθ and the task error e = k(x) − y_d(θ) at the samples (θ_a, x_a) (rows of X):
// IKSystem.sample in the core. False where a chart is singular or a step is not finite
// at one of them: the Python side then samples the batch itself (and reports that).
bool sample(FrameTask &task, Inverse &inverse, const TrackPath &path, double gamma, const VectorXd &theta,
            const RowMatrix &X, RowMatrix &dX, RowMatrix &E);

}  // namespace extjac
