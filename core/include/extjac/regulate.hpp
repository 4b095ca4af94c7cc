// Point-to-point IK: the discrete algorithm x ← x − γ J#(x) (k(x) − y_d) until the
// task error is within tolerance (extjac.regulate), one point or a batch.
#pragma once

#include "extjac/inverses.hpp"

namespace extjac {

// How a regulation ended; the Python side maps these onto extjac.Status.
enum RegulationStatus : int { kConverged = 0, kNotConverged = 1, kKinematic = 2, kAlgorithmic = 3, kChart = 4 };

struct RegulationOptions {
  double tol_p = 1e-6, tol_o = 1e-6, gain = 1.0;
  long max_iterations = 100;
  bool clamp = false;  // project every iterate onto [v_lower, v_upper] (in v coordinates)
  bool box = false;    // report whether the answer is within [v_lower, v_upper] (up to 1e-9)
  VectorXd v_lower, v_upper;
};

// Whether x is within the box of displacements [lower, upper] up to tol (JointLimits.contains).
bool within(const JointMap &map, const VectorXd &x, const VectorXd &lower, const VectorXd &upper, double tol);

struct Regulation {
  VectorXd x;
  int status = kNotConverged;
  long iterations = 0;
  double err_p = 0, err_o = 0, condition = 0;
  bool inside = true;  // within the box, when options.box
};

Regulation regulate(FrameTask &task, Inverse &inverse, const VectorXd &x0, const VectorXd &y,
                    const RegulationOptions &options);

}  // namespace extjac
