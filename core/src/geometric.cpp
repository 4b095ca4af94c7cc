// The geometric design's characteristic equation (extjac.augmenters.geometric, RK4).
//
// The same arithmetic as the Python reference: classical fixed-step RK4 from t = 1 to
// t = 0 of dz/dt = −ω(Φ_t(y, z))·X̃(y), Φ_t(y, z) = (t y + (1 − t) c, z), X̃ = (y − c, 0),
// every point of a batch in lockstep (so that a singular ω is reported at the same
// stage and point as numpy's batch). Dh by central differences of h, or by the
// variational equation ds/dt = a s + g with the analytic contraction
// Σ_j X̃_j ∂ω_j/∂x_l = −λᵀ (∂J/∂x_l) ω, λ = J_O⁻ᵀ X̃_O (from J ω = 0 and ω_k = 1).
#include "extjac/geometric.hpp"
#include "extjac/deadline.hpp"

#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/tuple.h>

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "extjac/bindings.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace extjac {


Geometric::Geometric(const FrameTask &task, const GeometricOptions &options) : task_(task), o_(options) {
  const int n = task_.n();
  if (n - task_.m() != 1) {
    throw std::invalid_argument("the geometric design needs redundancy r = 1; this task has r = " +
                                std::to_string(n - task_.m()));
  }
  if (o_.leaf < 0 || o_.leaf >= n) throw std::invalid_argument("leaf coordinate out of range");
  if (o_.zero_leaf.size() != n) throw std::invalid_argument("zero_leaf must have n entries");
  if (o_.steps < 1) throw std::invalid_argument("steps must be at least 1");
  o_.zero_leaf[o_.leaf] = 0.0;
  screw_joints_ = true;
  for (std::size_t j = 1; j < task_.model().joints.size(); ++j) {
    const std::string kind = task_.model().joints[j].shortname();
    const bool revolute = kind == "JointModelRX" || kind == "JointModelRY" || kind == "JointModelRZ" ||
                          kind == "JointModelRevoluteUnaligned" || kind == "JointModelRUBX" ||
                          kind == "JointModelRUBY" || kind == "JointModelRUBZ" ||
                          kind == "JointModelRevoluteUnboundedUnaligned";
    const bool prismatic = kind == "JointModelPX" || kind == "JointModelPY" || kind == "JointModelPZ" ||
                           kind == "JointModelPrismaticUnaligned";
    screw_joints_ = screw_joints_ && (revolute || prismatic);
  }
  p_.resize(n);
  w_.resize(n);
  XO_.resize(n - 1);
}

void Geometric::omega() {
  // ω_O = −J_O⁻¹ J_L, ω_k = 1 from the chart-free Jacobian (TaskCodistribution)
  const int n = task_.n(), k = o_.leaf, rows = task_.spatial_rows();
  task_.placement_and_jacobian(p_, position_, rotation_, J6_);  // the full 6 × n: the contraction needs it
  JO_.resize(rows, n - 1);
  JO_.leftCols(k) = J6_.topLeftCorner(rows, k);
  JO_.rightCols(n - 1 - k) = J6_.topRightCorner(rows, n - 1 - k);
  lu_.compute(JO_);  // an exactly singular J_O: a zero pivot, inf/NaN in ω, caught by the check
  rhs_ = -J6_.col(k).head(rows);
  sol_.noalias() = lu_.solve(rhs_);
  w_.head(k) = sol_.head(k);
  w_[k] = 1.0;
  w_.tail(n - 1 - k) = sol_.tail(n - 1 - k);
}

bool Geometric::ill_conditioned() const {
  const auto d = lu_.matrixLU().diagonal().cwiseAbs();
  return !(d.minCoeff() > 1e-6 * d.maxCoeff());
}

void Geometric::forms_derivative_by_differences(const Eigen::Ref<const VectorXd> &Xt) {
  const int n = task_.n();
  constexpr double step = 1e-6;
  saved_p_ = p_;
  saved_w_ = w_;
  wX_.resize(n);
  for (int l = 0; l < n; ++l) {
    p_ = saved_p_;
    p_[l] += step;
    omega();
    const double plus = w_.dot(Xt);
    p_ = saved_p_;
    p_[l] -= step;
    omega();
    wX_[l] = (plus - w_.dot(Xt)) / (2 * step);
  }
  p_ = saved_p_;  // ω and its factors back at the stage point
  omega();
}

void Geometric::contraction() {
  if (!screw_joints_) {
    MatrixXd J_unused;
    task_.jacobian_derivative(p_, w_, J_unused, dJu_);
    return;
  }
  // In Pinocchio's v (parents before children; a joint off the frame's chain has a zero
  // column), with axes a_j (angular rows) and point velocities L_j (linear rows):
  // ∂a_j/∂v_l = a_l × a_j and ∂L_j/∂v_l = a_l × L_j for j ≥ l, ∂L_j/∂v_l = a_j × L_l for
  // j < l, so column l of Σ_j ∂J_j/∂v_l u_j is
  //   linear: a_l × Σ_{j≥l} L_j u_j + (Σ_{j<l} a_j u_j) × L_l,  angular: a_l × Σ_{j>l} a_j u_j;
  // in x, J_x = J_v T⁻¹ and u_v = T⁻¹ u.
  const JointMap &map = task_.joint_map();
  const int n = task_.n();
  if (map.identity) {
    Jv_ = J6_;
    uv_ = w_;
  } else {
    Jv_.noalias() = J6_ * map.T;
    uv_.noalias() = map.Tinv * w_;
  }
  dJv_.resize(6, n);
  Eigen::Vector3d before = Eigen::Vector3d::Zero(), after_a = Eigen::Vector3d::Zero(),
                  after_l = Eigen::Vector3d::Zero();
  for (int j = 0; j < n; ++j) {
    after_a += Jv_.block<3, 1>(3, j) * uv_[j];
    after_l += Jv_.block<3, 1>(0, j) * uv_[j];
  }
  for (int l = 0; l < n; ++l) {
    const Eigen::Vector3d a = Jv_.block<3, 1>(3, l), L = Jv_.block<3, 1>(0, l);
    after_a -= a * uv_[l];  // now Σ_{j>l}
    dJv_.block<3, 1>(0, l) = a.cross(after_l) + before.cross(L);
    dJv_.block<3, 1>(3, l) = a.cross(after_a);
    after_l -= L * uv_[l];  // Σ_{j>l} for the next column's Σ_{j≥l+1}
    before += a * uv_[l];
  }
  const int rows = task_.spatial_rows();
  if (map.identity) {
    dJu_ = dJv_.topRows(rows);
  } else {
    dJu_.noalias() = dJv_.topRows(rows) * map.Tinv;
  }
}

void Geometric::rhs(double t, const MatrixXd &X, const MatrixXd &Xt, const MatrixXd &U, bool sensitivity,
                    MatrixXd &dU) {
  const int n = task_.n(), k = o_.leaf, B = static_cast<int>(X.cols());
  dU.resize(U.rows(), B);
  int worst = -1;
  double worst_score = 0.0;
  SingularForms error;
  for (int b = 0; b < B; ++b) {
    p_ = t * X.col(b) + (1.0 - t) * o_.zero_leaf;
    p_[k] = U(0, b);
    omega();
    // Codistribution.check: leaf |det| = 1/‖ω‖ (0 where not finite) below singular_tol;
    // the worst point is a non-finite one, else the smallest |det| (the first of ties)
    double squares = 0.0;
    for (int i = 0; i < n; ++i) squares += w_[i] * w_[i];
    double det = 1.0 / std::sqrt(squares);
    if (!std::isfinite(det)) det = 0.0;
    if (!(det >= o_.singular_tol)) {
      const double score = w_.allFinite() ? det : -1.0;
      if (worst < 0 || score < worst_score) {
        worst = b, worst_score = score;
        error.point = p_, error.omega = w_;
      }
      continue;
    }
    if (worst >= 0) continue;  // the batch fails at this stage: nothing more to compute
    double dz = 0.0;
    for (int i = 0; i < n; ++i) dz += w_[i] * Xt(i, b);
    dU(0, b) = -dz;
    if (!sensitivity) continue;
    if (ill_conditioned()) {
      forms_derivative_by_differences(Xt.col(b));
    } else {
      // Σ_j X̃_j ∂ω_j/∂x_l = −λᵀ (∂J/∂x_l) ω with λ = J_O⁻ᵀ X̃_O
      contraction();
      XO_.head(k) = Xt.col(b).head(k);
      XO_.tail(n - 1 - k) = Xt.col(b).tail(n - 1 - k);
      lambda_.noalias() = lu_.transpose().solve(XO_);
      wX_.noalias() = -(dJu_.transpose() * lambda_);
    }
    const double a = -wX_[k];
    for (int i = 0; i < n; ++i) {
      const double g = i == k ? 0.0 : -(t * wX_[i] + w_[i]);
      dU(1 + i, b) = a * U(1 + i, b) + g;
    }
  }
  if (worst >= 0) {
    error.leaf = k;
    error.singular_tol = o_.singular_tol;
    throw error;
  }
}

void Geometric::integrate(const MatrixXd &X, bool sensitivity, MatrixXd &U) {
  const int n = task_.n(), k = o_.leaf, B = static_cast<int>(X.cols());
  Xt_ = X.colwise() - o_.zero_leaf;
  Xt_.row(k).setZero();
  U.setZero(sensitivity ? 1 + n : 1, B);
  U.row(0) = X.row(k);
  if (sensitivity) U.row(1 + k).setOnes();  // s(1) = e_k
  const double dt = -1.0 / o_.steps;
  double t = 1.0;
  const bool timed = std::isfinite(deadline_);
  for (int step = 0; step < o_.steps; ++step) {
    if ((timed && monotonic_seconds() > deadline_) || past_global_deadline()) throw DeadlinePassed();
    rhs(t, X, Xt_, U, sensitivity, K1_);
    Y_ = U + dt / 2 * K1_;
    rhs(t + dt / 2, X, Xt_, Y_, sensitivity, K2_);
    Y_ = U + dt / 2 * K2_;
    rhs(t + dt / 2, X, Xt_, Y_, sensitivity, K3_);
    Y_ = U + dt * K3_;
    rhs(t + dt, X, Xt_, Y_, sensitivity, K4_);
    U += dt / 6 * (K1_ + 2 * K2_ + 2 * K3_ + K4_);
    t += dt;
  }
}

VectorXd Geometric::values(const MatrixXd &X) {
  MatrixXd U;
  integrate(X, false, U);
  return U.row(0).transpose();
}

MatrixXd Geometric::fd_differentials(const MatrixXd &X) {
  // central differences, the 2 n N perturbed points in one lockstep batch ordered as
  // the reference's: every x + step e_j, then every x − step e_j
  const int n = task_.n(), N = static_cast<int>(X.cols());
  MatrixXd batch(n, 2 * N * n);
  for (int a = 0; a < N; ++a) {
    for (int j = 0; j < n; ++j) {
      batch.col(a * n + j) = X.col(a);
      batch(j, a * n + j) += o_.fd_step;
      batch.col(N * n + a * n + j) = X.col(a);
      batch(j, N * n + a * n + j) -= o_.fd_step;
    }
  }
  const VectorXd h = values(batch);
  MatrixXd D(N, n);
  for (int a = 0; a < N; ++a)
    for (int j = 0; j < n; ++j) D(a, j) = (h[a * n + j] - h[N * n + a * n + j]) / (2 * o_.fd_step);
  return D;
}

MatrixXd Geometric::differentials(const MatrixXd &X) {
  if (!o_.sensitivity) return fd_differentials(X);
  MatrixXd U;
  integrate(X, true, U);
  return U.bottomRows(task_.n()).transpose();
}

void Geometric::value(const VectorXd &x, VectorXd &h) {
  X1_ = x;
  integrate(X1_, false, U1_);
  h.resize(1);
  h[0] = U1_(0, 0);
}

void Geometric::differential(const VectorXd &x, MatrixXd &Dh) {
  X1_ = x;
  if (!o_.sensitivity) {
    Dh = fd_differentials(X1_);
    return;
  }
  integrate(X1_, true, U1_);
  Dh = U1_.bottomRows(task_.n()).transpose();
}

// ------------------------------------------------------------------- bindings
namespace {

using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

void translate(const std::exception_ptr &p, void *) {
  try {
    std::rethrow_exception(p);
  } catch (const SingularForms &e) {
    // the message of Codistribution.check, built by the Python side
    try {
      nb::object error = nb::module_::import_("extjac.augmenters.geometric")
                             .attr("_core_singular_error")(e.point, e.omega, e.leaf, e.singular_tol);
      PyErr_SetObject(reinterpret_cast<PyObject *>(Py_TYPE(error.ptr())), error.ptr());
    } catch (nb::python_error &failure) {
      failure.restore();
    }
  } catch (const DeadlinePassed &e) {
    try {
      nb::object error = nb::module_::import_("extjac.errors").attr("OutOfTime");
      PyErr_SetString(error.ptr(), e.what());
    } catch (nb::python_error &failure) {
      failure.restore();
    }
  }
}

// Run f with the GIL released and the deadline set for this call only.
template <typename F>
auto timed(Geometric &g, double deadline, F &&f) {
  struct Reset {
    Geometric &g;
    ~Reset() { g.set_deadline(std::numeric_limits<double>::infinity()); }
  } reset{g};
  g.set_deadline(deadline);
  nb::gil_scoped_release release;
  CallScope scope(deadline);
  return f();
}

}  // namespace

void bind_geometric(nb::module_ &m) {
  nb::register_exception_translator(&translate);
  const double inf = std::numeric_limits<double>::infinity();
  nb::class_<Geometric, Augmenter>(m, "Geometric")
      .def("__init__",
           [](Geometric *self, const FrameTask &task, int leaf, const VectorXd &zero_leaf, int steps,
              bool sensitivity, double fd_step, double singular_tol) {
             GeometricOptions o{leaf, zero_leaf, steps, sensitivity, fd_step, singular_tol};
             new (self) Geometric(task, o);
           },
           "task"_a, "leaf"_a, "zero_leaf"_a, "steps"_a, "sensitivity"_a, "fd_step"_a, "singular_tol"_a)
      .def("differential",
           [](Geometric &g, const VectorXd &x, double deadline) {
             return RowMatrixXd(timed(g, deadline, [&] { return g.differentials(x); }));
           },
           "x"_a, "deadline"_a = inf)
      .def("values",
           [](Geometric &g, const RowMatrixXd &X, double deadline) {
             const MatrixXd Xc = X.transpose();
             return VectorXd(timed(g, deadline, [&] { return g.values(Xc); }));
           },
           "X"_a, "deadline"_a = inf)
      .def("differentials",
           [](Geometric &g, const RowMatrixXd &X, double deadline) {
             const MatrixXd Xc = X.transpose();
             return RowMatrixXd(timed(g, deadline, [&] { return g.differentials(Xc); }));
           },
           "X"_a, "deadline"_a = inf)
      .def("integrate",
           // (h (N,), s(0) (N, n) or None): the RK4 of the reference's _rk4, all rows of X in lockstep
           [](Geometric &g, const RowMatrixXd &X, bool sensitivity, double deadline) {
             const MatrixXd Xc = X.transpose();
             MatrixXd U;
             timed(g, deadline, [&] {
               g.integrate(Xc, sensitivity, U);
               return 0;
             });
             const VectorXd h = U.row(0).transpose();
             if (!sensitivity) return nb::make_tuple(h, nb::none());
             return nb::make_tuple(h, RowMatrixXd(U.bottomRows(U.rows() - 1).transpose()));
           },
           "X"_a, "sensitivity"_a, "deadline"_a = inf)
      .def_prop_ro("leaf", [](const Geometric &g) { return g.options().leaf; })
      .def_prop_ro("steps", [](const Geometric &g) { return g.options().steps; })
      .def_prop_ro("sensitivity", [](const Geometric &g) { return g.options().sensitivity; })
      .def_prop_ro("fd_step", [](const Geometric &g) { return g.options().fd_step; });
}

}  // namespace extjac
