// The task map k(x) of one robot frame through Pinocchio: position, then the angles of
// an orientation chart, with its Jacobian J(x) in the joint coordinates x.
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include <pinocchio/multibody.hpp>

namespace extjac {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using Matrix3 = Eigen::Matrix3d;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// x = T v + c, with v Pinocchio's joint displacements from q0 (1-dof joints only: a
// bounded joint has one q entry, an unbounded revolute two, cos and sin).
struct JointMap {
  MatrixXd T, Tinv;
  VectorXd c, q0;
  std::vector<int> q_index, v_index;
  std::vector<bool> unbounded;
  bool identity = true;  // x = v exactly
  bool affine = true;    // q = q0 + T⁻¹ (x − c): no unbounded joint, q and v in the same order

  VectorXd q_of(const VectorXd &x) const;
  void q_of(const VectorXd &x, VectorXd &q) const;  // into q, no allocation once sized
  VectorXd v_of(const VectorXd &x) const;
  VectorXd x_of_v(const VectorXd &v) const;
};

// Where a chart cannot give angles or rates (gimbal lock, or a log chart at π).
struct ChartSingular {
  std::array<double, 3> angles{};
  double measure = 0.0;  // |det| of the Euler rate matrix, or the log chart's angle
};

enum class ChartKind { Position, Euler, Log };

// An orientation chart: angles of a rotation and the rate matrix E (angle rates = E ω).
struct Chart {
  ChartKind kind = ChartKind::Position;
  std::string name = "position";
  // Euler sequences: axis indices i, j, k (the third axis) and c (the last letter),
  // parity of (i, j, k), proper (i == c), the three axes and e_a × e_b.
  int i = 0, j = 0, k = 0, c = 0;
  double parity = 1.0;
  bool proper = false;
  double singular_tol = 1e-9;     // Euler: |det B| below which the chart is singular
  double singular_margin = 1e-6;  // log: the angle must stay below π − margin
  Eigen::Vector3d axis0, axis1, cross01;

  int n_angles() const { return kind == ChartKind::Position ? 0 : 3; }
  static Chart euler(const std::string &sequence, double singular_tol);
  static Chart log(double singular_margin);
  static Chart position();

  // Angles of R (on the branch nearest ref when given) and the rows E·Jw into rows.
  // Returns false and fills sing where the chart is singular. A log chart measures R
  // from exp3(ref), or from ref_rotation where the caller has it at hand (equal to it).
  bool one(const Matrix3 &R, const Eigen::Ref<const MatrixXd> &Jw, const double *ref, double *angles,
           Eigen::Ref<MatrixXd> rows, ChartSingular &sing, const Matrix3 *ref_rotation = nullptr) const;
  // The angles alone (and the chart's singularity check), with the 3 × 3 rate matrix
  // (angle rates = rate · ω) into rate where it is not nullptr.
  bool angles_of(const Matrix3 &R, const double *ref, double *angles, ChartSingular &sing,
                 const Matrix3 *ref_rotation, Matrix3 *rate) const;
};

// k(x), J(x) of one frame. Holds its own Pinocchio data: not shared between threads.
class FrameTask {
 public:
  FrameTask(const std::string &serialized_model, int frame_id, const Chart &chart, const JointMap &joint_map);
  FrameTask(const FrameTask &other);  // a copy with fresh Pinocchio data

  int n() const { return n_; }
  int m() const { return m_; }
  const Chart &chart() const { return chart_; }
  const JointMap &joint_map() const { return map_; }
  const pinocchio::Model &model() const { return model_; }
  int frame_id() const { return frame_id_; }

  // k (m) and J (m × n) at x, the angles on the branch of ref (m values, or nullptr).
  bool value_and_jacobian(const VectorXd &x, const double *ref, VectorXd &k, MatrixXd &J, ChartSingular &sing);
  // The same at the x of the last kinematics this task ran (value_and_jacobian,
  // spatial_jacobian, placement_and_jacobian), the angles on the branch of another ref:
  // the chart again on the placement and Jacobian kept, no kinematics.
  bool value_and_jacobian_again(const double *ref, VectorXd &k, MatrixXd &J, ChartSingular &sing);
  // k (m) alone at x: the kinematics without the Jacobian (has_jacobian() is then false
  // until the next value_and_jacobian), or again at the last x for another ref.
  bool value(const VectorXd &x, const double *ref, VectorXd &k, ChartSingular &sing);
  bool value_again(const double *ref, VectorXd &k, ChartSingular &sing);
  // Whether the last kinematics computed the Jacobian (value_and_jacobian_again needs it).
  bool has_jacobian() const { return has_jacobian_; }
  // The chart-free Jacobian: position rows, then world angular rows when the chart has
  // angles (3 × n or 6 × n); placement_and_jacobian gives the placement too.
  void spatial_jacobian(const VectorXd &x, MatrixXd &J);
  // ∂/∂x of the spatial Jacobian contracted with u: rows Σ_j ∂J_{:,j}/∂x_l u_j for each l
  // (a spatial_rows × n matrix), with J itself.
  void jacobian_derivative(const VectorXd &x, const VectorXd &u, MatrixXd &J, MatrixXd &dJu);
  // The frame's placement and its full 6 × n world-aligned Jacobian in x.
  void placement_and_jacobian(const VectorXd &x, Eigen::Vector3d &position, Matrix3 &rotation, MatrixXd &J6);
  int spatial_rows() const { return chart_.n_angles() == 0 ? 3 : 6; }

  // The null-space forms ω at each row of X (N × n), normalised on the leaf
  // coordinates: ω_O = −(J_O⁻¹ J_L)ᵀ, ω_L = I from the spatial Jacobian; rows of
  // W (N × r·n, form-major); inf where J_O is exactly singular. Runs on `threads`
  // threads, each with its own copy of the model and data.
  void null_forms(const RowMatrix &X, const std::vector<int> &leaf, RowMatrix &W, int threads);
  // Frame placements and full Jacobians at each row of X: position (N × 3),
  // rotation (N × 9, row-major) and J (N × 6n, row-major 6 × n blocks).
  void kinematics_batch(const RowMatrix &X, RowMatrix &position, RowMatrix &rotation, RowMatrix &J6, int threads);
  // This task for thread 0, a copy of its own (kept for later calls) for thread i > 0.
  FrameTask &worker(int i);

 private:
  // Run fn(task, begin, end) over [0, N) on up to `threads` threads (this task for
  // the first, copies kept for the others).
  template <class F>
  void parallel_rows(int N, int threads, F fn);
  std::vector<std::unique_ptr<FrameTask>> workers_;

  pinocchio::Model model_;
  pinocchio::Data data_;
  int frame_id_;
  Chart chart_;
  JointMap map_;
  int n_, m_;
  pinocchio::Data::Matrix6x J6_, dJ6_, J6x_;  // J6x_: J6_ in x (J_v T⁻¹)
  VectorXd q_;
  // A log chart's exp3 of the last ref's angles: the iterations of one target share it.
  std::array<double, 3> ref_angles_{};
  Matrix3 ref_rotation_ = Matrix3::Identity();
  bool ref_cached_ = false;
  bool has_jacobian_ = false;
  const Matrix3 *reference_rotation(const double *angles);

  void frame_jacobian(const VectorXd &x);
};

}  // namespace extjac
