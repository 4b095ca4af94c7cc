// FrameTask and JointMap: the task map of one frame, k(x) = (p(q), angles(R(q))).
#include "extjac/task.hpp"

#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/spatial.hpp>
#include <pinocchio/serialization.hpp>

#include <Eigen/LU>
#include <limits>
#include <stdexcept>
#include <thread>

namespace extjac {

VectorXd JointMap::v_of(const VectorXd &x) const {
  if (identity) return x;
  return Tinv * (x - c);
}

VectorXd JointMap::x_of_v(const VectorXd &v) const {
  if (identity) return v;
  return T * v + c;
}

VectorXd JointMap::q_of(const VectorXd &x) const {
  VectorXd q;
  q_of(x, q);
  return q;
}

void JointMap::q_of(const VectorXd &x, VectorXd &q) const {
  if (affine) {
    if (identity) {
      q = q0 + x;
    } else {
      q = q0;
      q.noalias() += Tinv * (x - c);
    }
    return;
  }
  const VectorXd v = v_of(x);
  q = q0;
  for (std::size_t a = 0; a < q_index.size(); ++a) {
    const int qi = q_index[a], vi = v_index[a];
    if (unbounded[a]) {
      q[qi] = std::cos(v[vi]);
      q[qi + 1] = std::sin(v[vi]);
    } else {
      q[qi] += v[vi];
    }
  }
}

FrameTask::FrameTask(const std::string &serialized_model, int frame_id, const Chart &chart, const JointMap &joint_map)
    : frame_id_(frame_id), chart_(chart), map_(joint_map) {
  model_.loadFromString(serialized_model);
  data_ = pinocchio::Data(model_);
  n_ = model_.nv;
  m_ = 3 + chart_.n_angles();
  J6_ = pinocchio::Data::Matrix6x::Zero(6, n_);
  dJ6_ = pinocchio::Data::Matrix6x::Zero(6, n_);
  J6x_ = J6_;
}

FrameTask::FrameTask(const FrameTask &other)
    : model_(other.model_), data_(other.model_), frame_id_(other.frame_id_), chart_(other.chart_),
      map_(other.map_), n_(other.n_), m_(other.m_), J6_(other.J6_), dJ6_(other.dJ6_), J6x_(other.J6x_) {}

void FrameTask::frame_jacobian(const VectorXd &x) {
  map_.q_of(x, q_);
  J6_.setZero();
  // runs the forward kinematics and updates the frame's placement too
  pinocchio::computeFrameJacobian(model_, data_, q_, frame_id_, pinocchio::LOCAL_WORLD_ALIGNED, J6_);
  if (!map_.identity) {
    J6x_.noalias() = J6_ * map_.Tinv;
    J6_.swap(J6x_);
  }
  has_jacobian_ = true;
}

bool FrameTask::value(const VectorXd &x, const double *ref, VectorXd &k, ChartSingular &sing) {
  map_.q_of(x, q_);
  pinocchio::forwardKinematics(model_, data_, q_);
  pinocchio::updateFramePlacement(model_, data_, frame_id_);
  has_jacobian_ = false;
  return value_again(ref, k, sing);
}

bool FrameTask::value_again(const double *ref, VectorXd &k, ChartSingular &sing) {
  const pinocchio::SE3 &M = data_.oMf[frame_id_];
  k.resize(m_);
  k.head<3>() = M.translation();
  if (m_ == 3) return true;
  const double *angles = ref == nullptr ? nullptr : ref + 3;
  return chart_.angles_of(M.rotation(), angles, k.data() + 3, sing, reference_rotation(angles), nullptr);
}

bool FrameTask::value_and_jacobian(const VectorXd &x, const double *ref, VectorXd &k, MatrixXd &J,
                                   ChartSingular &sing) {
  frame_jacobian(x);
  return value_and_jacobian_again(ref, k, J, sing);
}

bool FrameTask::value_and_jacobian_again(const double *ref, VectorXd &k, MatrixXd &J, ChartSingular &sing) {
  if (!has_jacobian_) throw std::logic_error("value_and_jacobian_again after kinematics without the Jacobian");
  const pinocchio::SE3 &M = data_.oMf[frame_id_];
  k.resize(m_);
  J.resize(m_, n_);
  k.head<3>() = M.translation();
  J.topRows<3>() = J6_.topRows<3>();
  if (m_ == 3) return true;
  const double *angles = ref == nullptr ? nullptr : ref + 3;
  return chart_.one(M.rotation(), J6_.bottomRows<3>(), angles, k.data() + 3, J.bottomRows(3), sing,
                    reference_rotation(angles));
}

const Matrix3 *FrameTask::reference_rotation(const double *angles) {
  if (chart_.kind != ChartKind::Log || angles == nullptr) return nullptr;
  if (!(ref_cached_ && angles[0] == ref_angles_[0] && angles[1] == ref_angles_[1] && angles[2] == ref_angles_[2])) {
    ref_rotation_ = pinocchio::exp3(Eigen::Vector3d(angles[0], angles[1], angles[2]));
    ref_angles_ = {angles[0], angles[1], angles[2]};
    ref_cached_ = true;
  }
  return &ref_rotation_;
}

void FrameTask::spatial_jacobian(const VectorXd &x, MatrixXd &J) {
  frame_jacobian(x);
  J = J6_.topRows(spatial_rows());
}

void FrameTask::placement_and_jacobian(const VectorXd &x, Eigen::Vector3d &position, Matrix3 &rotation,
                                       MatrixXd &J6) {
  frame_jacobian(x);
  J6 = J6_;
  const pinocchio::SE3 &M = data_.oMf[frame_id_];
  position = M.translation();
  rotation = M.rotation();
}

void FrameTask::jacobian_derivative(const VectorXd &x, const VectorXd &u, MatrixXd &J, MatrixXd &dJu) {
  // Linear rows: J_v = ∂p/∂v has a symmetric derivative, so Σ_j ∂J_j/∂v_l u_j is
  // column l of dJ/dt along v̇ = u. Angular rows: a joint axis a_j depends only on the
  // joints before it, ∂a_j/∂v_l = a_l × a_j, which gives dJ_l/dt + a_l × Ω, Ω = J_ω u.
  const VectorXd q = map_.q_of(x);
  const VectorXd uv = map_.identity ? u : VectorXd(map_.Tinv * u);
  pinocchio::computeJointJacobiansTimeVariation(model_, data_, q, uv);
  has_jacobian_ = false;  // J6_ below is in v, not x
  pinocchio::updateFramePlacement(model_, data_, frame_id_);
  J6_.setZero();
  dJ6_.setZero();
  pinocchio::getFrameJacobian(model_, data_, frame_id_, pinocchio::LOCAL_WORLD_ALIGNED, J6_);
  pinocchio::getFrameJacobianTimeVariation(model_, data_, frame_id_, pinocchio::LOCAL_WORLD_ALIGNED, dJ6_);
  const Eigen::Vector3d omega = J6_.bottomRows<3>() * uv;
  for (int l = 0; l < n_; ++l) {
    const Eigen::Vector3d a = J6_.block<3, 1>(3, l);
    dJ6_.block<3, 1>(3, l) += a.cross(omega);
  }
  const int rows = spatial_rows();
  if (map_.identity) {
    J = J6_.topRows(rows);
    dJu = dJ6_.topRows(rows);
  } else {
    J = J6_.topRows(rows) * map_.Tinv;
    dJu = dJ6_.topRows(rows) * map_.Tinv;
  }
}

FrameTask &FrameTask::worker(int i) {
  if (i == 0) return *this;
  while (static_cast<int>(workers_.size()) < i) workers_.push_back(std::make_unique<FrameTask>(*this));
  return *workers_[i - 1];
}

template <class F>
void FrameTask::parallel_rows(int N, int threads, F fn) {
  threads = std::max(1, std::min(threads, N / 64));  // too few rows: not worth a thread
  if (threads <= 1) {
    fn(*this, 0, N);
    return;
  }
  worker(threads - 1);  // the copies, made once
  std::vector<std::exception_ptr> failures(threads);
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t)
    pool.emplace_back([&, t] {
      try {
        fn(*workers_[t - 1], N * t / threads, N * (t + 1) / threads);
      } catch (...) {
        failures[t] = std::current_exception();  // raised after the join, not out of the thread
      }
    });
  try {
    fn(*this, 0, N / threads);
  } catch (...) {
    failures[0] = std::current_exception();
  }
  for (auto &th : pool) th.join();
  for (auto &f : failures)
    if (f) std::rethrow_exception(f);
}

namespace {
// ω at one configuration from its spatial Jacobian J (M × n, M = n − r): J_O S = −J_L,
// ω_O = Sᵀ, ω_L = I. M fixed at compile time (3 or 6 for a frame task): no allocation.
template <int M, class Jac>
void forms_at(const Jac &J, const std::vector<int> &leaf, const std::vector<int> &others, int n, double *w) {
  using Square = Eigen::Matrix<double, M, M>;
  using Tall = Eigen::Matrix<double, M, Eigen::Dynamic, 0, M, 64>;
  const int r = static_cast<int>(leaf.size());
  Square JO;
  Tall JL(M, r);
  for (int c = 0; c < M; ++c) JO.col(c) = J.col(others[c]).template head<M>();  // the spatial rows
  for (int c = 0; c < r; ++c) JL.col(c) = -J.col(leaf[c]).template head<M>();
  Eigen::PartialPivLU<Square> lu(JO);
  bool singular = false;
  for (int d = 0; d < M; ++d) singular = singular || !(lu.matrixLU()(d, d) != 0.0);
  for (int f = 0; f < r; ++f) {
    double *row = w + f * n;
    if (singular) {
      for (int c = 0; c < M; ++c) row[others[c]] = std::numeric_limits<double>::infinity();
    } else {
      const Eigen::Matrix<double, M, 1> s = lu.solve(JL.col(f));
      for (int c = 0; c < M; ++c) row[others[c]] = s[c];
    }
    row[leaf[f]] = 1.0;
  }
}

void forms_at_dynamic(const MatrixXd &J, const std::vector<int> &leaf, const std::vector<int> &others, int n,
                      double *w) {
  const int M = static_cast<int>(others.size()), r = static_cast<int>(leaf.size());
  MatrixXd JO(M, M), JL(M, r);
  for (int c = 0; c < M; ++c) JO.col(c) = J.col(others[c]);
  for (int c = 0; c < r; ++c) JL.col(c) = -J.col(leaf[c]);
  Eigen::PartialPivLU<MatrixXd> lu(JO);
  bool singular = false;
  for (int d = 0; d < M; ++d) singular = singular || !(lu.matrixLU()(d, d) != 0.0);
  const MatrixXd S = singular ? MatrixXd::Constant(M, r, std::numeric_limits<double>::infinity())
                              : MatrixXd(lu.solve(JL));
  for (int f = 0; f < r; ++f) {
    for (int c = 0; c < M; ++c) w[f * n + others[c]] = S(c, f);
    w[f * n + leaf[f]] = 1.0;
  }
}
}  // namespace

void FrameTask::null_forms(const RowMatrix &X, const std::vector<int> &leaf, RowMatrix &W, int threads) {
  const int N = static_cast<int>(X.rows()), n = n_, r = static_cast<int>(leaf.size());
  std::vector<int> others;
  for (int j = 0; j < n; ++j)
    if (std::find(leaf.begin(), leaf.end(), j) == leaf.end()) others.push_back(j);
  const int M = static_cast<int>(others.size());
  W.setZero(N, r * n);
  parallel_rows(N, threads, [&](FrameTask &task, int begin, int end) {
    VectorXd x(n);
    MatrixXd J;
    for (int a = begin; a < end; ++a) {
      x = X.row(a).transpose();
      task.frame_jacobian(x);  // the spatial rows are the first M of task.J6_
      double *w = W.row(a).data();
      if (M == 6 && r <= 64) {
        forms_at<6>(task.J6_, leaf, others, n, w);
      } else if (M == 3 && r <= 64) {
        forms_at<3>(task.J6_, leaf, others, n, w);
      } else {
        J = task.J6_.topRows(M);
        forms_at_dynamic(J, leaf, others, n, w);
      }
    }
  });
}

void FrameTask::kinematics_batch(const RowMatrix &X, RowMatrix &position, RowMatrix &rotation, RowMatrix &J6,
                                 int threads) {
  const int N = static_cast<int>(X.rows()), n = n_;
  position.resize(N, 3);
  rotation.resize(N, 9);
  J6.resize(N, 6 * n);
  parallel_rows(N, threads, [&](FrameTask &task, int begin, int end) {
    MatrixXd J;
    Eigen::Vector3d p;
    Matrix3 R;
    for (int a = begin; a < end; ++a) {
      task.placement_and_jacobian(X.row(a).transpose(), p, R, J);
      position.row(a) = p.transpose();
      for (int i = 0; i < 3; ++i)
        for (int c = 0; c < 3; ++c) rotation(a, 3 * i + c) = R(i, c);
      for (int i = 0; i < 6; ++i) J6.block(a, i * n, 1, n) = J.row(i);
    }
  });
}

}  // namespace extjac
