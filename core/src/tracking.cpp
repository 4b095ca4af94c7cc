// Eq. 2 by scipy's DOP853 in the core (see tracking.hpp): the loop of accepted steps of
// extjac.solver.continuous._integrate, with the GIL released, and its binding.
#include "extjac/tracking.hpp"
#include "extjac/deadline.hpp"

#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/tuple.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "extjac/bindings.hpp"

namespace extjac {

namespace {

// scipy.integrate._ivp.dop853_coefficients, printed by repr() (round-trip exact):
// A 16 × 16 row-major, C 16, B 12, E3 and E5 13, D 4 × 16.
constexpr double kA[256] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.05260015195876773, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0197250569845379, 0.0591751709536137, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.02958758547680685, 0.0, 0.08876275643042054, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.2413651341592667, 0.0, -0.8845494793282861, 0.924834003261792, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.037037037037037035, 0.0, 0.0, 0.17082860872947386, 0.12546768756682242, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.037109375, 0.0, 0.0, 0.17025221101954405, 0.06021653898045596, -0.017578125, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.03709200011850479, 0.0, 0.0, 0.17038392571223998, 0.10726203044637328, -0.015319437748624402, 0.008273789163814023, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.6241109587160757, 0.0, 0.0, -3.3608926294469414, -0.868219346841726, 27.59209969944671, 20.154067550477894, -43.48988418106996, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.47766253643826434, 0.0, 0.0, -2.4881146199716677, -0.590290826836843, 21.230051448181193, 15.279233632882423, -33.28821096898486, -0.020331201708508627, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -0.9371424300859873, 0.0, 0.0, 5.186372428844064, 1.0914373489967295, -8.149787010746927, -18.52006565999696, 22.739487099350505, 2.4936055526796523, -3.0467644718982196, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.273310147516538, 0.0, 0.0, -10.53449546673725, -2.0008720582248625, -17.9589318631188, 27.94888452941996, -2.8589982771350235, -8.87285693353063, 12.360567175794303, 0.6433927460157636, 0.0, 0.0, 0.0, 0.0, 0.0, 0.054293734116568765, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003, -5.801203960010585, 0.3111643669578199, -0.1521609496625161, 0.20136540080403034, 0.04471061572777259, 0.0, 0.0, 0.0, 0.0, 0.056167502283047954, 0.0, 0.0, 0.0, 0.0, 0.0, 0.25350021021662483, -0.2462390374708025, -0.12419142326381637, 0.15329179827876568, 0.00820105229563469, 0.007567897660545699, -0.008298, 0.0, 0.0, 0.0, 0.03183464816350214, 0.0, 0.0, 0.0, 0.0, 0.028300909672366776, 0.053541988307438566, -0.05492374857139099, 0.0, 0.0, -0.00010834732869724932, 0.0003825710908356584, -0.00034046500868740456, 0.1413124436746325, 0.0, 0.0, -0.42889630158379194, 0.0, 0.0, 0.0, 0.0, -4.697621415361164, 7.683421196062599, 4.06898981839711, 0.3567271874552811, 0.0, 0.0, 0.0, -0.0013990241651590145, 2.9475147891527724, -9.15095847217987, 0.0};
constexpr double kC[16] = {0.0, 0.05260015195876773, 0.0789002279381516, 0.1183503419072274, 0.2816496580927726, 0.3333333333333333, 0.25, 0.3076923076923077, 0.6512820512820513, 0.6, 0.8571428571428571, 1.0, 1.0, 0.1, 0.2, 0.7777777777777778};
constexpr double kB[12] = {0.054293734116568765, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003, -5.801203960010585, 0.3111643669578199, -0.1521609496625161, 0.20136540080403034, 0.04471061572777259};
constexpr double kE3[13] = {-0.18980075407240762, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003, -5.801203960010585, -0.4226823213237919, -0.1521609496625161, 0.20136540080403034, 0.02265179219836082, 0.0};
constexpr double kE5[13] = {0.01312004499419488, 0.0, 0.0, 0.0, 0.0, -1.2251564463762044, -0.4957589496572502, 1.6643771824549864, -0.35032884874997366, 0.3341791187130175, 0.08192320648511571, -0.022355307863886294, 0.0};
constexpr double kD[64] = {-8.428938276109013, 0.0, 0.0, 0.0, 0.0, 0.5667149535193777, -3.0689499459498917, 2.38466765651207, 2.117034582445028, -0.871391583777973, 2.2404374302607883, 0.6315787787694688, -0.08899033645133331, 18.148505520854727, -9.194632392478356, -4.436036387594894, 10.427508642579134, 0.0, 0.0, 0.0, 0.0, 242.28349177525817, 165.20045171727028, -374.5467547226902, -22.113666853125306, 7.733432668472264, -30.674084731089398, -9.332130526430229, 15.697238121770845, -31.139403219565178, -9.35292435884448, 35.81684148639408, 19.985053242002433, 0.0, 0.0, 0.0, 0.0, -387.0373087493518, -189.17813819516758, 527.8081592054236, -11.57390253995963, 6.8812326946963, -1.0006050966910838, 0.7777137798053443, -2.778205752353508, -60.19669523126412, 84.32040550667716, 11.99229113618279, -25.69393346270375, 0.0, 0.0, 0.0, 0.0, -154.18974869023643, -231.5293791760455, 357.6391179106141, 93.40532418362432, -37.45832313645163, 104.0996495089623, 29.8402934266605, -43.53345659001114, 96.32455395918828, -39.17726167561544, -149.72683625798564};

constexpr int kStages = 12;         // DOP853.n_stages
constexpr int kExtended = 16;       // N_STAGES_EXTENDED: three more stages for the dense output
constexpr int kPower = 7;           // INTERPOLATOR_POWER: rows of F
constexpr double kSafety = 0.9;     // scipy.integrate._ivp.rk.SAFETY
constexpr double kMinFactor = 0.2;  // MIN_FACTOR
constexpr double kMaxFactor = 10;   // MAX_FACTOR
constexpr double kExponent = -1.0 / (7 + 1);  // −1 / (error_estimator_order + 1)
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.141592653589793;  // np.pi

using Clock = std::chrono::steady_clock;

// One run: the right-hand side with its buffers, and the DOP853 step around it.
class Tracker {
 public:
  Tracker(FrameTask &task, Inverse &inverse, const TrackPath &path, double gamma, const TrackOptions &o)
      : task_(task), inverse_(inverse), path_(path), gamma_(gamma), o_(o), n_(task.n()), K_(kExtended, n_ + 1) {
    const double seconds = std::min(o.seconds, 1e9);  // an unlimited budget: no overflow of the clock
    deadline_ = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  }

  long evaluations = 0;
  int stop = kTrackReached;
  int sign = 0;  // sign of det at the last right-hand side (0: none)

  // dz/dθ at (θ, z) into out; false (stop set) past the deadline or where the Python
  // side must take over: a singular chart or a non-finite value.
  bool rhs(double theta, const VectorXd &z, Eigen::Ref<Eigen::RowVectorXd> out, double *condition = nullptr) {
    if (Clock::now() > deadline_ || past_global_deadline()) return halt(kTrackDeadline);
    ++evaluations;
    x_ = z.head(n_);
    if (!std::isfinite(x_.dot(x_))) return halt(kTrackEvent);
    path_.at(theta, y_, dy_);
    if (!task_.value_and_jacobian(x_, y_.data(), k_, J_, sing_)) return halt(kTrackEvent);
    const Step s = inverse_.step(x_, J_, dy_ - gamma_ * (k_ - y_));
    if (!s.dx.allFinite()) return halt(kTrackEvent);
    out.head(n_) = s.dx.transpose();
    out[n_] = s.dx.dot(s.dx);
    sign = s.sign;
    if (condition != nullptr) *condition = s.condition;
    return true;
  }

  // One accepted step from s (scipy's RungeKutta._step_impl and rk_step), the stages in K_;
  // false where it stops instead.
  bool step(TrackState &s, double &t_new, VectorXd &y_new, VectorXd &f_new, double &condition) {
    const double t = s.t;
    const double min_step = 10 * std::abs(std::nextafter(t, kInf) - t);
    double h_abs = s.h_abs < min_step ? min_step : s.h_abs;  // max_step is inf
    bool rejected = false;
    f_new.resize(n_ + 1);
    while (true) {
      if (h_abs < min_step) return halt(kTrackEvent);  // scipy's TOO_SMALL_STEP failure: Python reports it
      t_new = t + h_abs;
      if (t_new - o_.t_bound > 0) t_new = o_.t_bound;
      const double h = t_new - t;
      h_abs = std::abs(h);
      K_.row(0) = s.f.transpose();
      for (int a = 1; a < kStages; ++a) {
        if (!rhs(t + kC[a] * h, s.y + combination(a, kA + kExtended * a) * h, K_.row(a))) return false;
      }
      y_new = s.y + h * combination(kStages, kB);
      if (!rhs(t + h, y_new, K_.row(kStages), &condition)) return false;
      f_new = K_.row(kStages).transpose();
      const double error = error_norm(h, s.y, y_new);
      if (!std::isfinite(error)) return halt(kTrackEvent);  // scipy rejects and retries: Python does it
      if (error < 1) {
        double factor = error == 0 ? kMaxFactor : std::min(kMaxFactor, kSafety * std::pow(error, kExponent));
        if (rejected) factor = std::min(1.0, factor);
        s.h_abs = h_abs * factor;
        return true;
      }
      h_abs *= std::max(kMinFactor, kSafety * std::pow(error, kExponent));
      rejected = true;
    }
  }

  // F of Dop853DenseOutput for the step (t_old, y_old) → (t_new, y_new, f_new) of length h,
  // after the three extra stages (DOP853._dense_output_impl).
  bool dense(double t_old, double h, const VectorXd &y_old, const VectorXd &y_new, const VectorXd &f_new,
             RowMatrix &F) {
    for (int a = kStages + 1; a < kExtended; ++a) {
      if (!rhs(t_old + kC[a] * h, y_old + combination(a, kA + kExtended * a) * h, K_.row(a))) return false;
    }
    const VectorXd delta = y_new - y_old, f_old = K_.row(0).transpose();
    F.resize(kPower, n_ + 1);
    F.row(0) = delta.transpose();
    F.row(1) = (h * f_old - delta).transpose();
    F.row(2) = (2 * delta - h * (f_new + f_old)).transpose();
    for (int r = 0; r < 4; ++r) F.row(3 + r) = h * combination(kExtended, kD + kExtended * r).transpose();
    return true;
  }

 private:
  FrameTask &task_;
  Inverse &inverse_;
  const TrackPath &path_;
  double gamma_;
  const TrackOptions &o_;
  int n_;
  RowMatrix K_;
  Clock::time_point deadline_;
  VectorXd x_, y_, dy_, k_;
  MatrixXd J_;
  ChartSingular sing_;

  bool halt(int why) {
    stop = why;
    return false;
  }

  // Σ_{j < count} w_j K_j (np.dot(K[:count].T, w[:count])).
  VectorXd combination(int count, const double *w) const {
    VectorXd out = VectorXd::Zero(n_ + 1);
    for (int j = 0; j < count; ++j) out += w[j] * K_.row(j).transpose();
    return out;
  }

  // DOP853._estimate_error_norm: |h| ‖e5‖² / sqrt((‖e5‖² + 0.01 ‖e3‖²) N), each error over
  // the scale atol + max(|y|, |y_new|) rtol.
  double error_norm(double h, const VectorXd &y, const VectorXd &y_new) const {
    const VectorXd scale = o_.atol.array() + y.cwiseAbs().cwiseMax(y_new.cwiseAbs()).array() * o_.rtol;
    const VectorXd e5 = combination(kStages + 1, kE5).cwiseQuotient(scale);
    const VectorXd e3 = combination(kStages + 1, kE3).cwiseQuotient(scale);
    const double n5 = e5.squaredNorm(), n3 = e3.squaredNorm();
    if (n5 == 0 && n3 == 0) return 0.0;
    return std::abs(h) * n5 / std::sqrt((n5 + 0.01 * n3) * static_cast<double>(scale.size()));
  }
};

// Whether Dop853DenseOutput is finite at the step's middle (the check of _integrate).
bool finite_midpoint(const RowMatrix &F, const VectorXd &y_old, double t_old, double t) {
  const double x = (0.5 * (t_old + t) - t_old) / (t - t_old);
  Eigen::RowVectorXd y = Eigen::RowVectorXd::Zero(F.cols());
  for (int i = 0; i < kPower; ++i) {
    y += F.row(kPower - 1 - i);
    y *= i % 2 == 0 ? x : 1 - x;
  }
  return (y + y_old.transpose()).allFinite();
}

}  // namespace

void TrackPath::at(double theta, VectorXd &y, VectorXd &dy) const {
  y = start;
  dy = VectorXd::Zero(start.size());
  if (!circle) return;
  const double w = 2 * kPi / period, phi = w * theta, c = std::cos(phi), s = std::sin(phi);
  y.head<3>() += radius * ((c - 1) * u + s * v);
  dy.head<3>() = radius * w * (-s * u + c * v);
}

Tracking track(FrameTask &task, Inverse &inverse, const TrackPath &path, double gamma, const TrackState &start,
               const TrackOptions &options) {
  Tracker tracker(task, inverse, path, gamma, options);
  const int N = task.n() + 1;
  Tracking out;
  TrackState s = start;
  std::vector<double> y_old, f, F;
  // the sign of det at the start, against which the first step's end is compared
  Eigen::RowVectorXd f0(N);
  int previous = tracker.rhs(s.t, s.y, f0) ? tracker.sign : 0;
  tracker.evaluations = 0;  // not one of the Python path's evaluations
  tracker.stop = kTrackReached;
  double t_new = s.t, condition = 0;
  VectorXd y_new, f_new;
  RowMatrix Fs;
  while (s.t - options.t_bound < 0) {
    if (out.steps >= options.max_steps) {
      tracker.stop = kTrackSteps;
      break;
    }
    const double h_abs = s.h_abs;
    if (!tracker.step(s, t_new, y_new, f_new, condition)) break;
    const int sign = tracker.sign;
    if (!y_new.allFinite() || !tracker.dense(s.t, t_new - s.t, s.y, y_new, f_new, Fs) ||
        !finite_midpoint(Fs, s.y, s.t, t_new) || !(condition <= inverse.cond_max()) ||
        (previous != 0 && sign != previous)) {
      s.h_abs = h_abs;  // the step is Python's to take again, from the same state
      tracker.stop = tracker.stop == kTrackDeadline ? kTrackDeadline : kTrackEvent;
      break;
    }
    previous = sign;
    out.t_old.push_back(s.t);
    out.t.push_back(t_new);
    y_old.insert(y_old.end(), s.y.data(), s.y.data() + N);
    f.insert(f.end(), f_new.data(), f_new.data() + N);
    F.insert(F.end(), Fs.data(), Fs.data() + kPower * N);
    ++out.steps;
    s.t = t_new, s.y = y_new, s.f = f_new;
  }
  // a step that stopped part way leaves s.h_abs as it was: step() sets it only on success
  const long S = out.steps;
  out.y_old = Eigen::Map<const RowMatrix>(y_old.data(), S, N);
  out.f = Eigen::Map<const RowMatrix>(f.data(), S, N);
  out.F = Eigen::Map<const RowMatrix>(F.data(), S, kPower * N);
  out.end = s;
  out.evaluations = tracker.evaluations;
  out.stop = tracker.stop;
  return out;
}

bool sample(FrameTask &task, Inverse &inverse, const TrackPath &path, double gamma, const VectorXd &theta,
            const RowMatrix &X, RowMatrix &dX, RowMatrix &E) {
  const long K = theta.size();
  dX.resize(K, task.n());
  E.resize(K, task.m());
  VectorXd x, y, dy, k;
  MatrixXd J;
  ChartSingular sing;
  for (long a = 0; a < K; ++a) {
    x = X.row(a).transpose();
    path.at(theta[a], y, dy);
    if (!task.value_and_jacobian(x, y.data(), k, J, sing)) return false;
    E.row(a) = (k - y).transpose();
    const Step s = inverse.step(x, J, dy - gamma * (k - y));
    if (!s.dx.allFinite()) return false;
    dX.row(a) = s.dx.transpose();
  }
  return true;
}

namespace nb = nanobind;
using namespace nb::literals;

namespace {

// track(...) → (t_old (S,), t (S,), y_old (S, N), f (S, N), F (S, 7 N), t, y, f, h_abs, stop, evaluations)
nb::tuple track_binding(FrameTask &task, Inverse &inverse, bool circle, const VectorXd &start, double radius,
                        double period, const Eigen::Vector3d &u, const Eigen::Vector3d &v, double gamma, double t,
                        const VectorXd &y, const VectorXd &f, double h_abs, double t_bound, double rtol,
                        const VectorXd &atol, long max_steps, double seconds) {
  const TrackPath path{circle, start, radius, period, u, v};
  TrackOptions options{t_bound, rtol, atol, max_steps, seconds};
  Tracking r;
  const double deadline = python_deadline();
  {
    nb::gil_scoped_release release;
    CallScope scope(deadline);
    r = track(task, inverse, path, gamma, TrackState{t, h_abs, y, f}, options);
  }
  const long S = r.steps;
  const Eigen::VectorXd t_old = Eigen::Map<const VectorXd>(r.t_old.data(), S);
  const Eigen::VectorXd t_end = Eigen::Map<const VectorXd>(r.t.data(), S);
  return nb::make_tuple(t_old, t_end, r.y_old, r.f, r.F, r.end.t, r.end.y, r.end.f, r.end.h_abs, r.stop,
                        r.evaluations);
}

// sample(...) → (dX (K, n), E (K, m)), or None where the Python side must sample.
nb::object sample_binding(FrameTask &task, Inverse &inverse, bool circle, const VectorXd &start, double radius,
                          double period, const Eigen::Vector3d &u, const Eigen::Vector3d &v, double gamma,
                          const VectorXd &theta, const RowMatrix &X) {
  const TrackPath path{circle, start, radius, period, u, v};
  RowMatrix dX, E;
  bool ok;
  const double deadline = python_deadline();
  {
    nb::gil_scoped_release release;
    CallScope scope(deadline);
    ok = sample(task, inverse, path, gamma, theta, X, dX, E);
  }
  return ok ? nb::object(nb::make_tuple(dX, E)) : nb::none();
}

}  // namespace

void bind_tracking(nb::module_ &m) {
  m.def("track", &track_binding, "task"_a, "inverse"_a, "circle"_a, "start"_a, "radius"_a, "period"_a, "u"_a,
        "v"_a, "gamma"_a, "t"_a, "y"_a, "f"_a, "h_abs"_a, "t_bound"_a, "rtol"_a, "atol"_a, "max_steps"_a,
        "seconds"_a);
  m.def("track_sample", &sample_binding, "task"_a, "inverse"_a, "circle"_a, "start"_a, "radius"_a, "period"_a,
        "u"_a, "v"_a, "gamma"_a, "theta"_a, "X"_a);
  m.attr("TRACK_REACHED") = static_cast<int>(kTrackReached);
  m.attr("TRACK_STEPS") = static_cast<int>(kTrackSteps);
  m.attr("TRACK_DEADLINE") = static_cast<int>(kTrackDeadline);
  m.attr("TRACK_EVENT") = static_cast<int>(kTrackEvent);
}

}  // namespace extjac
