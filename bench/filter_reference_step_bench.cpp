// The reference filter step of issue 17 (docs/performance.md "## Filters: reference step"):
// the Song 5-state model ([pe, pn, ve, vn, ψ], S eq. 16), predict + ONE stacked update per
// 0.01 s step — wheel speed every step, compass every 10th step, 2–4 ranges once a second —
// the step reference filter libraries are timed on. Benchmarked for fusion-ekf's EKF
// (Joseph and simple form), the generic UKF on the same stacked update ("plain UKF") and
// fukf (two local UKFs, S eq. 18–37: ranges to filter 1, wheel + compass to filter 2, master
// fusion and reset at 10 Hz).
//
// Before anything is timed, each benchmark runs its tagnav filter over the whole input
// sequence beside a textbook recursion written here independently (plain Eigen, dynamic
// sizes, its own motion and measurement models, no tagnav filter code) and stops with an
// error unless every step's state and covariance agree to kAgreement: a fast wrong filter
// cannot pass. The timed loop also counts heap allocations (operator new is replaced in
// this executable) and reports them per step (the filters promise none).
#include <benchmark/benchmark.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "tagnav/estimators/song_common.hpp"
#include "tagnav/filter/ekf.hpp"
#include "tagnav/filter/federated.hpp"
#include "tagnav/filter/ukf.hpp"

// --- allocation counter (this executable only) -------------------------------------------------
// malloc and friends are interposed (glibc's __libc_* entry points do the work), so Eigen's
// aligned_malloc and operator new are both counted.
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* p);
}
namespace {
std::atomic<long> g_allocations{0};
void count_allocation() { g_allocations.fetch_add(1, std::memory_order_relaxed); }
}  // namespace
extern "C" {
void* malloc(std::size_t size) noexcept {
  count_allocation();
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) noexcept {
  count_allocation();
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  count_allocation();
  return __libc_realloc(p, size);
}
void* memalign(std::size_t alignment, std::size_t size) noexcept {
  count_allocation();
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  count_allocation();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  count_allocation();
  *out = __libc_memalign(alignment, size);
  return *out != nullptr ? 0 : 12;  // ENOMEM
}
void free(void* p) noexcept { __libc_free(p); }
}

namespace {

namespace song = tagnav::estimators::song;
namespace filter = tagnav::filter;
using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr double kDt = 0.01;         // 100 Hz IMU / wheel (S §6)
constexpr int kSteps = 1000;         // 10 s of input, replayed cyclically
constexpr double kAgreement = 1e-9;  // max |tagnav − reference| over x and P, every step
constexpr double kPi = 3.14159265358979323846;
constexpr double kWheelSigma = 0.1;      // [m/s]
constexpr double kCompassSigma = 0.035;  // [rad]
constexpr double kRangeSigma = 1.0;      // [m]

// --- the input sequence -----------------------------------------------------------------------

struct Tag {
  Eigen::Vector3d p_tag_enu;
  Eigen::Vector3d p_antenna_body;
};

struct Step {
  Eigen::Vector3d u;  // [ax, ay, ωz]
  double wheel = 0.0;
  bool has_compass = false;
  double compass = 0.0;
  std::vector<Tag> tags;  // empty except once a second
  std::vector<double> ranges;
};

struct Sequence {
  std::vector<Step> steps;
  song::State x0;
  song::StateMatrix P0;
};

// A car at 8 m/s along a tunnel (walls at y = ±3 m, a tag every 6 m on each), a gentle
// weave, noisy sensors; ranges from antennas with lever arms (the 3-D model of
// song::predict_range, heights equal).
const Sequence& sequence() {
  static const Sequence seq = [] {
    Sequence s;
    std::mt19937_64 rng(17);
    std::normal_distribution<double> unit(0.0, 1.0);
    double pe = 0.0, pn = 0.0, v = 8.0, psi = 0.02;
    for (int k = 0; k < kSteps; ++k) {
      Step step;
      const double t = k * kDt;
      const double ax = 0.3 * std::sin(0.7 * t);
      const double wz = 0.05 * std::sin(0.9 * t);
      step.u =
          Eigen::Vector3d(ax + 0.1 * unit(rng), v * wz + 0.1 * unit(rng), wz + 0.0035 * unit(rng));
      pe += v * std::cos(psi) * kDt;
      pn += v * std::sin(psi) * kDt;
      v += ax * kDt;
      psi += wz * kDt;
      step.wheel = v + kWheelSigma * unit(rng);
      if (k % 10 == 0) {
        step.has_compass = true;
        step.compass = std::remainder(psi + kCompassSigma * unit(rng), 2.0 * kPi);
      }
      if (k % 100 == 0) {
        const int count = 2 + (k / 100) % 3;  // 2, 3, 4 ranges
        const double base = 6.0 * std::floor(pe / 6.0);
        for (int i = 0; i < count; ++i) {
          Tag tag;
          tag.p_tag_enu = Eigen::Vector3d(base + 6.0 * (i / 2), (i % 2 == 0) ? 3.0 : -3.0, 0.0);
          tag.p_antenna_body =
              Eigen::Vector3d(i % 2 == 0 ? 1.2 : -0.8, i % 2 == 0 ? 0.6 : -0.6, 0.0);
          const double c = std::cos(psi), sn = std::sin(psi);
          const Eigen::Vector3d antenna(
              pe + c * tag.p_antenna_body.x() - sn * tag.p_antenna_body.y(),
              pn + sn * tag.p_antenna_body.x() + c * tag.p_antenna_body.y(), 0.0);
          step.tags.push_back(tag);
          step.ranges.push_back((antenna - tag.p_tag_enu).norm() + kRangeSigma * 0.3 * unit(rng));
        }
      }
      s.steps.push_back(step);
    }
    s.x0 << 0.5, -0.3, 7.5, 0.3, 0.0;
    s.P0 = (song::State() << 1.0, 1.0, 0.25, 0.25, 0.01).finished().asDiagonal();
    return s;
  }();
  return seq;
}

// The tagnav measurements of each step, built once (not timed).
struct Measurements {
  std::vector<song::FusionMeasurement> stacked;  // ranges + wheel + compass (EKF, UKF)
  std::vector<song::FusionMeasurement> rfid;     // fukf filter 1: ranges only
  std::vector<song::FusionMeasurement> vehicle;  // fukf filter 2: wheel + compass
  std::vector<VectorXd> z_stacked, z_rfid, z_vehicle;
};

const Measurements& measurements() {
  static const Measurements all = [] {
    Measurements m;
    for (const Step& step : sequence().steps) {
      song::FusionMeasurement rfid;
      for (std::size_t i = 0; i < step.tags.size(); ++i) {
        song::RangeObservation r;
        r.tag_id = static_cast<tagnav::io::TagId>(i);
        r.p_tag_enu = step.tags[i].p_tag_enu;
        r.p_antenna_body = step.tags[i].p_antenna_body;
        r.range_m = step.ranges[i];
        r.sigma_m = kRangeSigma;
        rfid.ranges.push_back(r);
      }
      song::FusionMeasurement vehicle;
      vehicle.has_wheel = true;
      vehicle.wheel_speed_mps = step.wheel;
      vehicle.wheel_sigma_mps = kWheelSigma;
      vehicle.has_compass = step.has_compass;
      vehicle.compass_yaw_rad = step.compass;
      vehicle.compass_sigma_rad = kCompassSigma;
      song::FusionMeasurement stacked = vehicle;
      stacked.ranges = rfid.ranges;
      m.z_stacked.push_back(stacked.measured());
      m.z_rfid.push_back(rfid.measured());
      m.z_vehicle.push_back(vehicle.measured());
      m.stacked.push_back(std::move(stacked));
      m.rfid.push_back(std::move(rfid));
      m.vehicle.push_back(std::move(vehicle));
    }
    return m;
  }();
  return all;
}

// --- the textbook reference (independent of tagnav's models and filters) ---------------------

double wrap(double a) { return std::remainder(a, 2.0 * kPi); }

struct ReferenceModel {
  song::MotionNoise noise;  // the same numbers as the tagnav model's defaults
  VectorXd f(const VectorXd& x, const Eigen::Vector3d& u, double dt) const {
    const double c = std::cos(x(4)), s = std::sin(x(4));
    const double ae = u(0) * c - u(1) * s, an = u(0) * s + u(1) * c;
    VectorXd y(5);
    y << x(0) + x(2) * dt + 0.5 * ae * dt * dt, x(1) + x(3) * dt + 0.5 * an * dt * dt,
        x(2) + ae * dt, x(3) + an * dt, wrap(x(4) + u(2) * dt);
    return y;
  }
  MatrixXd F(const VectorXd& x, const Eigen::Vector3d& u, double dt) const {
    const double c = std::cos(x(4)), s = std::sin(x(4));
    const double ae = u(0) * c - u(1) * s, an = u(0) * s + u(1) * c;
    MatrixXd J = MatrixXd::Identity(5, 5);
    J(0, 2) = J(1, 3) = dt;
    J(0, 4) = -0.5 * an * dt * dt;
    J(1, 4) = 0.5 * ae * dt * dt;
    J(2, 4) = -an * dt;
    J(3, 4) = ae * dt;
    return J;
  }
  // Q = G diag(σa², σa², σω²) G^T + diag(q) dt, with G = ∂f/∂u written out.
  MatrixXd Q(const VectorXd& x, double dt) const {
    const double c = std::cos(x(4)), s = std::sin(x(4)), h = 0.5 * dt * dt;
    MatrixXd G = MatrixXd::Zero(5, 3);
    G(0, 0) = h * c, G(0, 1) = -h * s, G(1, 0) = h * s, G(1, 1) = h * c;
    G(2, 0) = dt * c, G(2, 1) = -dt * s, G(3, 0) = dt * s, G(3, 1) = dt * c, G(4, 2) = dt;
    const double sa2 = noise.accel_sigma_mps2 * noise.accel_sigma_mps2;
    const double sg2 = noise.gyro_sigma_radps * noise.gyro_sigma_radps;
    const VectorXd sigma = (VectorXd(3) << sa2, sa2, sg2).finished();
    const VectorXd q = (VectorXd(5) << noise.q_position_m2ps, noise.q_position_m2ps,
                        noise.q_velocity_m2ps3, noise.q_velocity_m2ps3, noise.q_yaw_rad2ps)
                           .finished();
    return G * sigma.asDiagonal() * G.transpose() + MatrixXd(q.asDiagonal()) * dt;
  }
};

// Which rows a reference measurement has, and its h, H, R, z.
struct ReferenceMeasurement {
  const Step* step = nullptr;
  bool ranges = false, wheel = false, compass = false;
  int rows() const {
    return (ranges ? static_cast<int>(step->tags.size()) : 0) + (wheel ? 1 : 0) +
           (compass && step->has_compass ? 1 : 0);
  }
  bool angle_row(int row) const { return compass && step->has_compass && row == rows() - 1; }
  Eigen::Vector3d antenna(const Tag& tag, const VectorXd& x) const {
    const double c = std::cos(x(4)), s = std::sin(x(4));
    const Eigen::Vector3d& l = tag.p_antenna_body;
    return {x(0) + c * l.x() - s * l.y(), x(1) + s * l.x() + c * l.y(), l.z()};
  }
  VectorXd h(const VectorXd& x) const {
    VectorXd z(rows());
    int row = 0;
    if (ranges) {
      for (const Tag& tag : step->tags) z(row++) = (antenna(tag, x) - tag.p_tag_enu).norm();
    }
    if (wheel) z(row++) = x(2) * std::cos(x(4)) + x(3) * std::sin(x(4));
    if (compass && step->has_compass) z(row++) = x(4);
    return z;
  }
  MatrixXd H(const VectorXd& x) const {
    MatrixXd J = MatrixXd::Zero(rows(), 5);
    int row = 0;
    const double c = std::cos(x(4)), s = std::sin(x(4));
    if (ranges) {
      for (const Tag& tag : step->tags) {
        const Eigen::Vector3d d = antenna(tag, x) - tag.p_tag_enu;
        const double r = d.norm();
        const Eigen::Vector3d& l = tag.p_antenna_body;
        J(row, 0) = d.x() / r;
        J(row, 1) = d.y() / r;
        J(row, 4) = (d.x() * (-s * l.x() - c * l.y()) + d.y() * (c * l.x() - s * l.y())) / r;
        ++row;
      }
    }
    if (wheel) {
      J(row, 2) = c;
      J(row, 3) = s;
      J(row, 4) = -x(2) * s + x(3) * c;
      ++row;
    }
    if (compass && step->has_compass) J(row, 4) = 1.0;
    return J;
  }
  MatrixXd R() const {
    VectorXd v(rows());
    int row = 0;
    if (ranges) {
      for (std::size_t i = 0; i < step->tags.size(); ++i) v(row++) = kRangeSigma * kRangeSigma;
    }
    if (wheel) v(row++) = kWheelSigma * kWheelSigma;
    if (compass && step->has_compass) v(row++) = kCompassSigma * kCompassSigma;
    return v.asDiagonal();
  }
  VectorXd z() const {
    VectorXd v(rows());
    int row = 0;
    if (ranges) {
      for (double r : step->ranges) v(row++) = r;
    }
    if (wheel) v(row++) = step->wheel;
    if (compass && step->has_compass) v(row++) = step->compass;
    return v;
  }
};

struct ReferenceEkf {
  ReferenceModel model;
  bool joseph = true;
  VectorXd x;
  MatrixXd P;
  void predict(const Eigen::Vector3d& u, double dt) {
    const MatrixXd F = model.F(x, u, dt);
    const MatrixXd Q = model.Q(x, dt);
    x = model.f(x, u, dt);
    P = F * P * F.transpose() + Q;
  }
  void update(const ReferenceMeasurement& m) {
    if (m.rows() == 0) return;
    const MatrixXd H = m.H(x), R = m.R();
    VectorXd y = m.z() - m.h(x);
    for (int i = 0; i < y.size(); ++i) {
      if (m.angle_row(i)) y(i) = wrap(y(i));
    }
    const MatrixXd S = H * P * H.transpose() + R;
    const MatrixXd K = P * H.transpose() * S.inverse();
    x += K * y;
    x(4) = wrap(x(4));
    const MatrixXd A = MatrixXd::Identity(5, 5) - K * H;
    P = joseph ? MatrixXd(A * P * A.transpose() + K * R * K.transpose()) : MatrixXd(A * P);
  }
};

// Merwe points with α = 1, β = 2, κ = 0 (tagnav's defaults): λ = 0, points x ± √n L_i,
// W^m = (0, 1/2n, ...), W^c = (2, 1/2n, ...).
struct ReferenceUkf {
  ReferenceModel model;
  double q_scale = 1.0;
  VectorXd x;
  MatrixXd P;
  static constexpr int n = 5;
  static VectorXd wm() {
    VectorXd w = VectorXd::Constant(2 * n + 1, 0.5 / n);
    w(0) = 0.0;
    return w;
  }
  static VectorXd wc() {
    VectorXd w = VectorXd::Constant(2 * n + 1, 0.5 / n);
    w(0) = 2.0;
    return w;
  }
  MatrixXd points() const {
    const MatrixXd L = P.llt().matrixL();
    MatrixXd X(n, 2 * n + 1);
    X.col(0) = x;
    for (int i = 0; i < n; ++i) {
      X.col(1 + i) = x + std::sqrt(double(n)) * L.col(i);
      X.col(1 + n + i) = x - std::sqrt(double(n)) * L.col(i);
    }
    return X;
  }
  // Weighted mean of the columns; rows in `angles` as atan2(Σ w sin, Σ w cos).
  static VectorXd mean(const MatrixXd& X, const std::vector<bool>& angles) {
    VectorXd m = X * wm();
    for (int r = 0; r < X.rows(); ++r) {
      if (!angles[static_cast<std::size_t>(r)]) continue;
      double s = 0.0, c = 0.0;
      for (int i = 0; i < X.cols(); ++i) {
        s += wm()(i) * std::sin(X(r, i));
        c += wm()(i) * std::cos(X(r, i));
      }
      m(r) = std::atan2(s, c);
    }
    return m;
  }
  static MatrixXd deviations(const MatrixXd& X, const VectorXd& m,
                             const std::vector<bool>& angles) {
    MatrixXd D = X.colwise() - m;
    for (int r = 0; r < X.rows(); ++r) {
      if (!angles[static_cast<std::size_t>(r)]) continue;
      for (int i = 0; i < X.cols(); ++i) D(r, i) = wrap(D(r, i));
    }
    return D;
  }
  static std::vector<bool> state_angles() { return {false, false, false, false, true}; }
  void predict(const Eigen::Vector3d& u, double dt) {
    MatrixXd X = points();
    for (int i = 0; i < X.cols(); ++i) X.col(i) = model.f(X.col(i), u, dt);
    const VectorXd xm = mean(X, state_angles());
    const MatrixXd D = deviations(X, xm, state_angles());
    P = D * wc().asDiagonal() * D.transpose() + q_scale * model.Q(x, dt);
    x = xm;
  }
  void update(const ReferenceMeasurement& m) {
    const int rows = m.rows();
    if (rows == 0) return;
    const MatrixXd X = points();
    MatrixXd Z(rows, X.cols());
    for (int i = 0; i < X.cols(); ++i) Z.col(i) = m.h(X.col(i));
    std::vector<bool> angles(static_cast<std::size_t>(rows));
    for (int r = 0; r < rows; ++r) angles[static_cast<std::size_t>(r)] = m.angle_row(r);
    const VectorXd zm = mean(Z, angles);
    const MatrixXd DZ = deviations(Z, zm, angles);
    const MatrixXd DX = deviations(X, x, state_angles());
    const MatrixXd Pzz = DZ * wc().asDiagonal() * DZ.transpose() + m.R();
    const MatrixXd Pxz = DX * wc().asDiagonal() * DZ.transpose();
    const MatrixXd K = Pxz * Pzz.inverse();
    VectorXd y = m.z() - zm;
    for (int r = 0; r < rows; ++r) {
      if (angles[static_cast<std::size_t>(r)]) y(r) = wrap(y(r));
    }
    x += K * y;
    x(4) = wrap(x(4));
    P -= K * Pzz * K.transpose();
  }
};

// S eq. (36)-(37) and the reset of eq. (34), angles unwrapped to the first filter's branch.
void reference_fuse(std::array<ReferenceUkf, 2>& locals, const std::array<double, 2>& betas) {
  MatrixXd information = MatrixXd::Zero(5, 5);
  VectorXd information_state = VectorXd::Zero(5);
  for (const ReferenceUkf& local : locals) {
    VectorXd x = local.x;
    x(4) = locals[0].x(4) + wrap(x(4) - locals[0].x(4));
    const MatrixXd Y = local.P.inverse();
    information += Y;
    information_state += Y * x;
  }
  const MatrixXd Pg = information.inverse();
  VectorXd xg = Pg * information_state;
  xg(4) = wrap(xg(4));
  for (int j = 0; j < 2; ++j) {
    locals[static_cast<std::size_t>(j)].x = xg;
    locals[static_cast<std::size_t>(j)].P = Pg / betas[static_cast<std::size_t>(j)];
    locals[static_cast<std::size_t>(j)].q_scale = 1.0 / betas[static_cast<std::size_t>(j)];
  }
}

// S §5.4's rule: fewer than 4 tags in the last RFID cycle -> β = (0.05, 0.95), else (0.8, 0.2).
std::array<double, 2> betas_for(std::size_t tags) {
  return tags < 4 ? std::array<double, 2>{0.05, 0.95} : std::array<double, 2>{0.8, 0.2};
}

template <class A, class B>
double max_difference(const A& a, const B& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

// --- the tagnav side ---------------------------------------------------------------------------

using Ekf = filter::Ekf<song::MotionModel>;
using Ukf = filter::Ukf<song::MotionModel>;

struct TagnavFukf {
  std::array<Ukf, 2> locals;
  std::size_t last_tags = 0;
  explicit TagnavFukf(const Sequence& s)
      : locals{Ukf(song::MotionModel{}, s.x0, s.P0), Ukf(song::MotionModel{}, s.x0, s.P0)} {
    reset(s);
  }
  void reset(const Sequence& s) {
    const auto betas = betas_for(0);
    for (int j = 0; j < 2; ++j) {
      locals[static_cast<std::size_t>(j)].reset(s.x0, s.P0 / betas[static_cast<std::size_t>(j)]);
      locals[static_cast<std::size_t>(j)].set_process_noise_scale(
          1.0 / betas[static_cast<std::size_t>(j)]);
    }
    last_tags = 0;
  }
  // One 0.01 s step k; false when an update was not applied.
  bool step(int k, const Step& step, const Measurements& m) {
    bool ok = true;
    for (auto& local : locals) ok &= local.predict(step.u, kDt).ok();
    if (!step.tags.empty()) {
      ok &= locals[0]
                .update(m.rfid[static_cast<std::size_t>(k)], m.z_rfid[static_cast<std::size_t>(k)])
                .applied();
      last_tags = step.tags.size();
    }
    ok &= locals[1]
              .update(m.vehicle[static_cast<std::size_t>(k)],
                      m.z_vehicle[static_cast<std::size_t>(k)])
              .applied();
    if (k % 10 == 0) {  // 10 Hz output: fuse and reset (S eq. 34-37)
      const std::array<filter::LocalEstimate<5>, 2> estimates = {
          filter::LocalEstimate<5>{locals[0].state(), locals[0].covariance()},
          filter::LocalEstimate<5>{locals[1].state(), locals[1].covariance()}};
      const auto fused = filter::fuse_estimates<5>(
          estimates, [](int i) { return song::MotionModel::is_angle(i); });
      ok &= fused.ok();
      const auto betas = betas_for(last_tags);
      for (int j = 0; j < 2; ++j) {
        locals[static_cast<std::size_t>(j)].reset(fused.x,
                                                  fused.P / betas[static_cast<std::size_t>(j)]);
        locals[static_cast<std::size_t>(j)].set_process_noise_scale(
            1.0 / betas[static_cast<std::size_t>(j)]);
      }
    }
    return ok;
  }
};

// Runs tagnav and reference side by side over the sequence; the largest difference of x and P.
double cross_check_ekf(bool joseph, bool& all_applied) {
  const Sequence& s = sequence();
  const Measurements& m = measurements();
  filter::EkfOptions options;
  options.joseph_form = joseph;
  Ekf ekf(song::MotionModel{}, s.x0, s.P0, options);
  ReferenceEkf ref{ReferenceModel{}, joseph, s.x0, s.P0};
  double worst = 0.0;
  all_applied = true;
  for (int k = 0; k < kSteps; ++k) {
    const Step& step = s.steps[static_cast<std::size_t>(k)];
    all_applied &= ekf.predict(step.u, kDt).ok();
    all_applied &=
        ekf.update(m.stacked[static_cast<std::size_t>(k)], m.z_stacked[static_cast<std::size_t>(k)])
            .applied();
    ref.predict(step.u, kDt);
    ref.update(ReferenceMeasurement{&step, true, true, true});
    worst = std::max(
        {worst, max_difference(ekf.state(), ref.x), max_difference(ekf.covariance(), ref.P)});
  }
  return worst;
}

double cross_check_ukf(bool& all_applied) {
  const Sequence& s = sequence();
  const Measurements& m = measurements();
  Ukf ukf(song::MotionModel{}, s.x0, s.P0);
  ReferenceUkf ref{ReferenceModel{}, 1.0, s.x0, s.P0};
  double worst = 0.0;
  all_applied = true;
  for (int k = 0; k < kSteps; ++k) {
    const Step& step = s.steps[static_cast<std::size_t>(k)];
    all_applied &= ukf.predict(step.u, kDt).ok();
    all_applied &=
        ukf.update(m.stacked[static_cast<std::size_t>(k)], m.z_stacked[static_cast<std::size_t>(k)])
            .applied();
    ref.predict(step.u, kDt);
    ref.update(ReferenceMeasurement{&step, true, true, true});
    worst = std::max(
        {worst, max_difference(ukf.state(), ref.x), max_difference(ukf.covariance(), ref.P)});
  }
  return worst;
}

double cross_check_fukf(bool& all_applied) {
  const Sequence& s = sequence();
  const Measurements& m = measurements();
  TagnavFukf fukf(s);
  std::array<ReferenceUkf, 2> ref{ReferenceUkf{ReferenceModel{}, 1.0, s.x0, s.P0},
                                  ReferenceUkf{ReferenceModel{}, 1.0, s.x0, s.P0}};
  {
    const auto betas = betas_for(0);
    for (int j = 0; j < 2; ++j) {
      ref[static_cast<std::size_t>(j)].P = s.P0 / betas[static_cast<std::size_t>(j)];
      ref[static_cast<std::size_t>(j)].q_scale = 1.0 / betas[static_cast<std::size_t>(j)];
    }
  }
  std::size_t last_tags = 0;
  double worst = 0.0;
  all_applied = true;
  for (int k = 0; k < kSteps; ++k) {
    const Step& step = s.steps[static_cast<std::size_t>(k)];
    all_applied &= fukf.step(k, step, m);
    for (auto& local : ref) local.predict(step.u, kDt);
    if (!step.tags.empty()) {
      ref[0].update(ReferenceMeasurement{&step, true, false, false});
      last_tags = step.tags.size();
    }
    ref[1].update(ReferenceMeasurement{&step, false, true, true});
    if (k % 10 == 0) reference_fuse(ref, betas_for(last_tags));
    for (int j = 0; j < 2; ++j) {
      worst = std::max({worst,
                        max_difference(fukf.locals[static_cast<std::size_t>(j)].state(),
                                       ref[static_cast<std::size_t>(j)].x),
                        max_difference(fukf.locals[static_cast<std::size_t>(j)].covariance(),
                                       ref[static_cast<std::size_t>(j)].P)});
    }
  }
  return worst;
}

// Stops the benchmark with an error unless the cross-check passed.
bool checked(benchmark::State& state, double worst, bool all_applied) {
  state.counters["max_diff_vs_reference"] = worst;
  if (!all_applied) {
    state.SkipWithError("an update or predict was not applied");
    return false;
  }
  if (!(worst <= kAgreement)) {
    state.SkipWithError(
        ("differs from the reference recursion by " + std::to_string(worst)).c_str());
    return false;
  }
  return true;
}

void report_allocations(benchmark::State& state, long allocations) {
  state.counters["allocs_per_step"] =
      benchmark::Counter(static_cast<double>(allocations), benchmark::Counter::kAvgIterations);
}

void BM_ReferenceStepEkf(benchmark::State& state) {
  const bool joseph = state.range(0) != 0;
  bool applied = true;
  if (!checked(state, cross_check_ekf(joseph, applied), applied)) return;
  const Sequence& s = sequence();
  const Measurements& m = measurements();
  filter::EkfOptions options;
  options.joseph_form = joseph;
  Ekf ekf(song::MotionModel{}, s.x0, s.P0, options);
  int k = 0;
  const long allocations_before = g_allocations.load();
  for (auto _ : state) {
    if (k == kSteps) {
      k = 0;
      ekf.reset(s.x0, s.P0);
    }
    const auto uk = static_cast<std::size_t>(k);
    benchmark::DoNotOptimize(ekf.predict(s.steps[uk].u, kDt));
    benchmark::DoNotOptimize(ekf.update(m.stacked[uk], m.z_stacked[uk]));
    ++k;
  }
  report_allocations(state, g_allocations.load() - allocations_before);
  state.SetLabel(joseph ? "fusion-ekf EKF, Joseph form" : "fusion-ekf EKF, simple form");
}
BENCHMARK(BM_ReferenceStepEkf)->Arg(1)->Arg(0);

void BM_ReferenceStepUkf(benchmark::State& state) {
  bool applied = true;
  if (!checked(state, cross_check_ukf(applied), applied)) return;
  const Sequence& s = sequence();
  const Measurements& m = measurements();
  Ukf ukf(song::MotionModel{}, s.x0, s.P0);
  int k = 0;
  const long allocations_before = g_allocations.load();
  for (auto _ : state) {
    if (k == kSteps) {
      k = 0;
      ukf.reset(s.x0, s.P0);
    }
    const auto uk = static_cast<std::size_t>(k);
    benchmark::DoNotOptimize(ukf.predict(s.steps[uk].u, kDt));
    benchmark::DoNotOptimize(ukf.update(m.stacked[uk], m.z_stacked[uk]));
    ++k;
  }
  report_allocations(state, g_allocations.load() - allocations_before);
  state.SetLabel("plain UKF (filter::Ukf, stacked update)");
}
BENCHMARK(BM_ReferenceStepUkf);

void BM_ReferenceStepFukf(benchmark::State& state) {
  bool applied = true;
  if (!checked(state, cross_check_fukf(applied), applied)) return;
  const Sequence& s = sequence();
  const Measurements& m = measurements();
  TagnavFukf fukf(s);
  int k = 0;
  const long allocations_before = g_allocations.load();
  for (auto _ : state) {
    if (k == kSteps) {
      k = 0;
      fukf.reset(s);
    }
    benchmark::DoNotOptimize(fukf.step(k, s.steps[static_cast<std::size_t>(k)], m));
    ++k;
  }
  report_allocations(state, g_allocations.load() - allocations_before);
  state.SetLabel("fukf: 2 local UKFs + fusion at 10 Hz");
}
BENCHMARK(BM_ReferenceStepFukf);

}  // namespace
