// Orientation charts for one rotation: the closed forms of extjac.charts (Euler, log).
#include <cmath>
#include <stdexcept>

#include <pinocchio/spatial.hpp>

#include "extjac/task.hpp"

namespace extjac {

namespace {
constexpr double kTwoPi = 2.0 * M_PI;

// the representative of angle a nearest r, shifted by whole turns; nearbyint rounds
// half to even, as Python's round() does in the reference implementation
double nearest_turn(double a, double r) { return a + kTwoPi * std::nearbyint((r - a) / kTwoPi); }
}  // namespace

Chart Chart::position() { return Chart(); }

Chart Chart::log(double singular_margin) {
  Chart c;
  c.kind = ChartKind::Log;
  c.name = "log";
  c.singular_margin = singular_margin;
  return c;
}

Chart Chart::euler(const std::string &seq, double singular_tol) {
  if (seq.size() != 3) throw std::invalid_argument("an Euler sequence has three letters");
  auto index = [](char a) {
    if (a < 'x' || a > 'z') throw std::invalid_argument("Euler axes are x, y, z");
    return a - 'x';
  };
  Chart c;
  c.kind = ChartKind::Euler;
  c.name = seq;
  c.i = index(seq[0]);
  c.j = index(seq[1]);
  c.k = 3 - c.i - c.j;
  c.c = index(seq[2]);
  c.proper = seq[0] == seq[2];
  const bool even = (c.i == 0 && c.j == 1) || (c.i == 1 && c.j == 2) || (c.i == 2 && c.j == 0);
  c.parity = even ? 1.0 : -1.0;
  c.singular_tol = singular_tol;
  c.axis0 = Eigen::Vector3d::Unit(c.i);
  c.axis1 = Eigen::Vector3d::Unit(c.j);
  c.cross01 = c.axis0.cross(c.axis1);
  return c;
}

bool Chart::one(const Matrix3 &R, const Eigen::Ref<const MatrixXd> &Jw, const double *ref, double *angles,
                Eigen::Ref<MatrixXd> rows, ChartSingular &sing, const Matrix3 *ref_rotation) const {
  Matrix3 rate;
  if (!angles_of(R, ref, angles, sing, ref_rotation, &rate)) return false;
  rows.noalias() = rate * Jw;
  return true;
}

bool Chart::angles_of(const Matrix3 &R, const double *ref, double *angles, ChartSingular &sing,
                      const Matrix3 *ref_rotation, Matrix3 *rate) const {
  if (kind == ChartKind::Log) {
    Matrix3 rel = R;
    if (ref != nullptr) {
      rel = (ref_rotation != nullptr ? *ref_rotation : pinocchio::exp3(Eigen::Vector3d(ref[0], ref[1], ref[2])))
                .transpose() * R;
    }
    double angle;  // log3's own θ, which Jlog3 takes (Jlog3(R) would take log3 of R again)
    const Eigen::Vector3d v = pinocchio::log3(rel, angle);
    const double theta = std::sqrt(v.dot(v));
    if (theta > M_PI - singular_margin) {
      sing.measure = theta;
      return false;
    }
    for (int a = 0; a < 3; ++a) angles[a] = ref == nullptr ? v[a] : ref[a] + v[a];
    if (rate != nullptr) {
      Matrix3 Jlog;
      pinocchio::Jlog3(angle, v, Jlog);
      rate->noalias() = Jlog * R.transpose();
    }
    return true;
  }
  // Euler (module docstring of extjac.charts): Tait–Bryan R = R_i(α) R_j(β) R_k(γ):
  // sin β = s R_ik; proper R = R_i(α) R_j(β) R_i(γ): cos β = R_ii.
  const double s = parity;
  double a0, a1, a2;
  if (proper) {
    a1 = std::atan2(std::hypot(R(i, j), R(i, k)), R(i, i));
    a0 = std::atan2(R(j, i), -s * R(k, i));
    a2 = std::atan2(R(i, j), s * R(i, k));
  } else {
    a1 = std::atan2(s * R(i, k), std::hypot(R(i, i), R(i, j)));
    a0 = std::atan2(-s * R(j, k), R(k, k));
    a2 = std::atan2(-s * R(i, j), R(i, i));
  }
  if (ref != nullptr) {
    // the nearer of the two triples describing R, each shifted by turns of 2π
    const double b0 = nearest_turn(a0, ref[0]), b1 = nearest_turn(a1, ref[1]), b2 = nearest_turn(a2, ref[2]);
    const double c0 = nearest_turn(a0 + M_PI, ref[0]);
    const double c1 = nearest_turn(proper ? -a1 : M_PI - a1, ref[1]);
    const double c2 = nearest_turn(a2 + M_PI, ref[2]);
    const double dc = (c0 - ref[0]) * (c0 - ref[0]) + (c1 - ref[1]) * (c1 - ref[1]) + (c2 - ref[2]) * (c2 - ref[2]);
    const double db = (b0 - ref[0]) * (b0 - ref[0]) + (b1 - ref[1]) * (b1 - ref[1]) + (b2 - ref[2]) * (b2 - ref[2]);
    if (dc < db) {
      a0 = c0, a1 = c1, a2 = c2;
    } else {
      a0 = b0, a1 = b1, a2 = b2;
    }
  }
  angles[0] = a0, angles[1] = a1, angles[2] = a2;
  // B = [e_a, R_a(α) e_b, R e_c]; E = B⁻¹ by cross products over det B (the chart is
  // singular where det B is, whether or not the rates are asked for)
  const Eigen::Vector3d e1 = axis0;
  const Eigen::Vector3d e2 = std::cos(a0) * axis1 + std::sin(a0) * cross01;
  const Eigen::Vector3d e3 = R.col(c);
  const Eigen::Vector3d r1 = e2.cross(e3);
  const double det = e1.dot(r1);
  if (!(std::abs(det) >= singular_tol)) {
    sing.angles = {a0, a1, a2};
    sing.measure = std::abs(det);
    return false;
  }
  if (rate != nullptr) {
    const double w = 1.0 / det;
    rate->row(0) = r1 * w;
    rate->row(1) = e3.cross(e1) * w;
    rate->row(2) = e1.cross(e2) * w;
  }
  return true;
}

}  // namespace extjac
