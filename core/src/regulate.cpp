// The regulation loop (extjac.regulate.regulate), step for step.
#include "extjac/regulate.hpp"

#include <cmath>
#include <limits>

namespace extjac {

namespace {
VectorXd clamped(const JointMap &map, const VectorXd &x, const RegulationOptions &o) {
  const VectorXd v = map.v_of(x).cwiseMax(o.v_lower).cwiseMin(o.v_upper);
  return map.x_of_v(v);
}
}  // namespace

bool within(const JointMap &map, const VectorXd &x, const VectorXd &lower, const VectorXd &upper, double tol) {
  const VectorXd v = map.v_of(x);
  for (int a = 0; a < v.size(); ++a)
    if (!(lower[a] - tol <= v[a] && v[a] <= upper[a] + tol)) return false;
  return true;
}

Regulation regulate(FrameTask &task, Inverse &inverse, const VectorXd &x0, const VectorXd &y,
                    const RegulationOptions &o) {
  Regulation out;
  out.x = x0;
  out.status = kNotConverged;
  out.condition = std::numeric_limits<double>::infinity();
  out.err_p = out.err_o = std::numeric_limits<double>::infinity();
  const int p_rows = std::min(3, task.m());
  VectorXd k, e;
  MatrixXd J;
  ChartSingular sing;
  int sign = 0;
  while (true) {
    if (!task.value_and_jacobian(out.x, y.data(), k, J, sing)) {
      out.status = kChart;  // the Python side measures the errors on the chart's branch
      break;
    }
    e = k - y;
    out.err_p = e.head(p_rows).norm();
    out.err_o = e.tail(task.m() - p_rows).norm();
    if (out.err_p <= o.tol_p && out.err_o <= o.tol_o) {
      out.status = kConverged;
      break;
    }
    if (out.iterations >= o.max_iterations) break;
    Step s = inverse.step(out.x, J, e);
    out.condition = s.condition;
    if (!(s.condition <= inverse.cond_max())) {
      out.status = inverse.kinematic(J) ? kKinematic : kAlgorithmic;
      break;
    }
    if (s.sign != 0 && sign != 0 && s.sign != sign) {
      out.status = kAlgorithmic;  // det changed sign: the step jumped over a singularity
      break;
    }
    sign = s.sign;
    VectorXd x_new = o.gain == 1.0 ? VectorXd(out.x - s.dx) : VectorXd(out.x - o.gain * s.dx);
    if (o.clamp) x_new = clamped(task.joint_map(), x_new, o);
    if (!std::isfinite(x_new.dot(x_new))) break;  // diverged: the last finite iterate
    out.x = x_new;
    ++out.iterations;
  }
  if (o.box) out.inside = within(task.joint_map(), out.x, o.v_lower, o.v_upper, 1e-9);
  return out;
}

}  // namespace extjac
