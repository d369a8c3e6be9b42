// The `tight` event loop (docs/methods/tight.md): time and value checks, reading conversion,
// the start search (a bank of filters, one per hypothesis), epochs, smoothing and lanes. The
// models live in tight_model.cpp, the filter in tight_filter.cpp, the start grid in
// tight_start.cpp, so another event pipeline can host them.
#include "tagnav/estimators/tight.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <numbers>
#include <variant>

#include "tagnav/core/error.hpp"
#include "tagnav/estimators/lane_recognition.hpp"
#include "tagnav/estimators/song_common.hpp"
#include "tagnav/estimators/tight_lanes.hpp"
#include "tagnav/estimators/tight_smoother.hpp"
#include "tagnav/estimators/tight_start.hpp"
#include "tagnav/geo/road.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/math/angles.hpp"
#include "tagnav/math/chi_square.hpp"
#include "tagnav/ranging/ranging_model.hpp"
#include "tagnav/site/tag_database.hpp"

namespace tagnav::estimators {
namespace {

using tight::kStateDim;
using tight::State;
using tight::StateMatrix;

// Epochs further ahead than this are counted without fix in one go (a corrupt timestamp far
// in the future must not make the output loop run for ages).
constexpr long long kMaxEpochsPerEvent = 100000;
// The road look-up (height, gradient) of a hypothesis is refreshed after it moved this far.
constexpr double kRoadCacheM = 0.5;
// T Table V: about -70 dBm at 1 m, free space (T eq. 1): the law on dBm data without a model.
constexpr double kDefaultR1Dbm = -70.0;
constexpr double kDefaultExponent = 2.0;

// The ranging model's forward map h(d) = expected_rssi(d) tabulated on a log10 d grid from
// the near-field floor to 1.5 × max_range_m, made non-increasing (pool-adjacent-violators:
// a stronger reading never means farther) and smoothed over ±kSmoothHalfWidth cells (a
// data-driven model's inverse is piecewise linear and noisy; the filter needs its slope).
bool tabulate_law(const ranging::RangingModel& model, double max_range_m, tight::RssiLaw& law) {
  constexpr double kStep = 0.02;  // decades
  constexpr int kSmoothHalfWidth = 4;
  const double lo = std::log10(law.min_distance_m);
  const double hi = std::log10(1.5 * max_range_m);
  const int count = static_cast<int>(std::ceil((hi - lo) / kStep)) + 1;
  std::vector<double> h(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    const double value = model.expected_rssi(std::pow(10.0, lo + i * kStep));
    if (!std::isfinite(value)) return false;
    h[static_cast<std::size_t>(i)] = value;
  }
  // Pool adjacent violators for a non-increasing sequence.
  std::vector<std::pair<double, int>> blocks;  // mean, size
  for (double value : h) {
    blocks.emplace_back(value, 1);
    while (blocks.size() > 1 && blocks[blocks.size() - 2].first < blocks.back().first) {
      auto [m2, n2] = blocks.back();
      blocks.pop_back();
      auto& [m1, n1] = blocks.back();
      m1 = (m1 * n1 + m2 * n2) / (n1 + n2);
      n1 += n2;
    }
  }
  std::vector<double> monotone;
  for (const auto& [mean, size] : blocks) monotone.insert(monotone.end(), size, mean);
  law.table.assign(monotone.size(), 0.0);
  for (int i = 0; i < count; ++i) {
    double sum = 0.0;
    int n = 0;
    for (int j = std::max(0, i - kSmoothHalfWidth); j <= std::min(count - 1, i + kSmoothHalfWidth);
         ++j, ++n) {
      sum += monotone[static_cast<std::size_t>(j)];
    }
    law.table[static_cast<std::size_t>(i)] = sum / n;
  }
  law.table_log10_d0 = lo;
  law.table_step = kStep;
  double h1 = 0.0;
  double slope = 0.0;
  const double r1_before = law.r1;
  law.r1 = 0.0;
  law.evaluate(1.0, 0.0, h1, slope);  // value at 1 m with no tag offset
  law.r1 = std::isfinite(h1) ? h1 : r1_before;
  return std::isfinite(h1);
}

}  // namespace

struct TightEstimator::Impl {
  struct RoadInfo {
    bool valid = false;
    Eigen::Vector2d at = Eigen::Vector2d::Zero();
    double height_m = 0.0;
    double gradient = 0.0;
    double heading_rad = 0.0;
  };
  struct Hypothesis {
    tight::TightFilter filter;
    RoadInfo road;
  };
  struct Reading {
    tight::RssiReading reading;
    double sigma = 1.0;
  };
  enum class Phase { kWaiting, kGathering, kSearching, kCommitted };

  EstimatorContext context;
  TightOptions options;
  tight::RssiLaw law;
  double gate_nis = 0.0;
  RunSummary summary;
  Phase phase = Phase::kWaiting;
  std::vector<Hypothesis> bank;
  double t_filter = 0.0;
  double t_search = 0.0;  // when the current search began
  std::optional<double> commit_time;
  std::optional<double> last_t;
  std::optional<long long> next_epoch;
  std::optional<io::ImuRecord> imu;
  std::optional<double> wheel;
  std::optional<double> compass;
  std::vector<io::Event> gathered;
  // Outputs.
  std::vector<tight::EpochRecord> records;  // committed filter's epochs (smooth / lag)
  std::optional<tight::LaneHmm> lane_hmm;
  std::optional<double> last_lane_t;

  Impl(const EstimatorContext& c, const TightOptions& o) : context(c), options(o) {
    options.validate();
    if (context.tags == nullptr) {
      throw Error("tags.csv", 0, "tag_id", "the tight method needs the tag database");
    }
    if (context.meta != nullptr && context.meta->imu.present && context.meta->imu.rate_hz > 0.0) {
      options.process_noise.imu_rate_hz = context.meta->imu.rate_hz;
    }
    resolve_law();
    if (options.gate_probability > 0.0) {
      gate_nis = math::chi_square_quantile(options.gate_probability, 1.0);
    }
    if (context.road != nullptr && options.lanes.enabled) {
      lane_hmm.emplace(context.road->lane_count(), options.lanes.change_rate_per_s);
    }
  }

  // Config r1 / exponent: the log-distance law; else a ranging model's forward map; else
  // T Table V / eq. (1) on dBm data. Non-dBm data without either is an error.
  void resolve_law() {
    const bool dbm = context.meta == nullptr || context.meta->rssi_unit == io::RssiUnit::kDbm;
    const bool configured = options.ranging.r1.has_value() || options.ranging.exponent.has_value();
    if (!configured && context.ranging != nullptr &&
        tabulate_law(*context.ranging, options.ranging.max_range_m, law)) {
      return;
    }
    law.table.clear();
    const auto& tags = context.tags->tags();
    const bool every_tag_has_r1 =
        !tags.empty() && std::all_of(tags.begin(), tags.end(),
                                     [](const site::Tag& tag) { return tag.r1.has_value(); });
    if (!dbm && (!options.ranging.exponent || (!options.ranging.r1 && !every_tag_has_r1))) {
      throw Error("dataset.yaml", 0, "rssi_unit",
                  "RSSI is not in dBm, so the default law (r1 = -70 dBm at 1 m, n = 2) does not "
                  "apply: give ranging: {r1: ..., exponent: ...} in the dataset's RSSI unit in "
                  "--config, or a ranging model (--ranging MODEL.txt)");
    }
    law.r1 = options.ranging.r1.value_or(kDefaultR1Dbm);
    law.exponent = options.ranging.exponent.value_or(kDefaultExponent);
  }

  // --- accounting ------------------------------------------------------------------------------
  void reject(const std::string& reason) { ++summary.rejected[reason]; }
  void ignore(const std::string& reason) { ++summary.ignored[reason]; }
  void use() { ++summary.events_used; }

  // --- the road under a hypothesis ---------------------------------------------------------------
  void refresh_road(Hypothesis& h) {
    const geo::Road* road = context.road;
    const State& x = h.filter.state();
    if (road == nullptr) {
      h.road.valid = true;
      h.road.height_m = options.vehicle_height_m;
      return;
    }
    const Eigen::Vector2d p = x.head<2>();
    if (h.road.valid && (p - h.road.at).norm() < kRoadCacheM) return;
    const Eigen::Vector3d p3(p.x(), p.y(), h.road.valid ? h.road.height_m : 0.0);
    const geo::RoadCoordinates rc = road->project(p3);
    h.road.valid = true;
    h.road.at = p;
    h.road.height_m = road->point_at(rc.station_m, rc.offset_m, 0.0).z();
    h.road.gradient = road->gradient_at(rc.station_m);
    h.road.heading_rad = road->heading_at(rc.station_m);
  }

  // The road-surface constraint (TightOptions::RoadConstraint): pseudo-measurements, not
  // events, so nothing to account for.
  void constrain_to_road(Hypothesis& h) {
    const geo::Road* road = context.road;
    if (road == nullptr || !options.road_constraint.enabled) return;
    const State& x = h.filter.state();
    const geo::RoadCoordinates rc = road->project(Eigen::Vector3d(x(0), x(1), h.road.height_m));
    const double limit = std::max(0.5 * road->width_m() - options.road_constraint.margin_m, 0.0);
    if (std::abs(rc.offset_m) > limit) {
      const Eigen::Vector3d normal = road->normal_at(rc.station_m);
      const Eigen::Vector3d centre = road->point_at(rc.station_m, 0.0);
      tight::ScalarPrediction offset;
      offset.value = normal.x() * (x(0) - centre.x()) + normal.y() * (x(1) - centre.y());
      offset.H(tight::kPe) = normal.x();
      offset.H(tight::kPn) = normal.y();
      tight::RowNoise noise;
      noise.sigma = options.road_constraint.sigma_m;
      static_cast<void>(h.filter.update(offset, std::copysign(limit, offset.value), noise));
    }
    if (options.road_constraint.heading_sigma_rad > 0.0) {
      const double heading = road->heading_at(rc.station_m);
      const double yaw = h.filter.state()(tight::kYaw);
      const double along = std::abs(math::angle_difference(yaw, heading)) <= 0.5 * std::numbers::pi
                               ? heading
                               : math::wrap_angle(heading + std::numbers::pi);
      tight::RowNoise noise;
      noise.sigma = options.road_constraint.heading_sigma_rad;
      noise.angle = true;
      tight::ScalarPrediction prediction;
      prediction.value = yaw;
      prediction.H(tight::kYaw) = 1.0;
      static_cast<void>(h.filter.update(prediction, along, noise));
    }
  }

  tight::ImuInput input_for(Hypothesis& h) {
    tight::ImuInput u;
    if (!imu || t_filter - imu->t > options.imu_timeout_s) return u;
    u.yaw_rate_radps = imu->gyro.z();
    u.accel_x_mps2 = imu->accel.x();
    if (context.road != nullptr) {
      refresh_road(h);
      const double along = std::cos(h.filter.state()(tight::kYaw) - h.road.heading_rad);
      u.pitch_rad = std::atan(h.road.gradient * along);
    }
    return u;
  }

  void advance(double t) {
    if (t <= t_filter) return;
    for (Hypothesis& h : bank) {
      const tight::ImuInput u = input_for(h);
      h.filter.predict(u, t - t_filter);
    }
    t_filter = t;
  }

  // --- epochs --------------------------------------------------------------------------------
  [[nodiscard]] double epoch_time(long long k) const {
    return static_cast<double>(k) / options.output_rate_hz;
  }

  void close_epochs(double t, bool inclusive, std::vector<Estimate>& out) {
    if (!next_epoch) return;
    const double rate = options.output_rate_hz;
    const auto last =
        static_cast<long long>(inclusive ? std::floor(t * rate) : std::ceil(t * rate) - 1);
    if (last - *next_epoch > kMaxEpochsPerEvent) {
      const long long skipped = last - kMaxEpochsPerEvent - *next_epoch;
      summary.epochs_without_fix += static_cast<std::size_t>(skipped);
      *next_epoch += skipped;
    }
    for (; *next_epoch <= last; ++*next_epoch) {
      const double te = epoch_time(*next_epoch);
      if ((inclusive && te > t) || (!inclusive && te >= t)) break;
      if (phase != Phase::kCommitted) {
        ++summary.epochs_without_fix;
        if (phase == Phase::kSearching) {
          advance(te);
          for (Hypothesis& h : bank) constrain_to_road(h);
          for (Hypothesis& h : bank) static_cast<void>(h.filter.close_epoch(te));
        }
        continue;
      }
      advance(te);
      constrain_to_road(bank.front());
      bank.front().filter.repair();
      on_record(bank.front().filter.close_epoch(te), out);
    }
  }

  void on_record(const tight::EpochRecord& record, std::vector<Estimate>& out) {
    if (options.smooth) {
      records.push_back(record);
      return;
    }
    if (options.smoother_lag_s > 0.0) {
      records.push_back(record);
      while (!records.empty() && record.t - records.front().t >= options.smoother_lag_s - 1e-9) {
        const std::vector<tight::SmoothedEpoch> smoothed = tight::smooth(records);
        emit(smoothed.front().t, smoothed.front().x, smoothed.front().P,
             records.front().signals_used, out);
        records.erase(records.begin());
      }
      return;
    }
    emit(record.t, record.x, record.P, record.signals_used, out);
  }

  void emit(double t, const State& x, const StateMatrix& P, int signals,
            std::vector<Estimate>& out) {
    Estimate e;
    e.t = t;
    double z = options.vehicle_height_m;
    if (context.road != nullptr) {
      const geo::RoadCoordinates rc = context.road->project(Eigen::Vector3d(x(0), x(1), 0.0));
      z = context.road->point_at(rc.station_m, rc.offset_m, 0.0).z();
    }
    e.position = Eigen::Vector3d(x(tight::kPe), x(tight::kPn), z);
    e.has_velocity = true;
    e.velocity =
        x(tight::kSpeed) * Eigen::Vector2d(std::cos(x(tight::kYaw)), std::sin(x(tight::kYaw)));
    e.has_yaw = true;
    e.yaw = x(tight::kYaw);
    e.has_covariance = true;
    e.covariance = P.block<2, 2>(tight::kPe, tight::kPe);
    e.signals_used = signals;
    if (!(e.position.allFinite() && e.velocity.allFinite() && std::isfinite(e.yaw) &&
          e.covariance.allFinite())) {
      ++summary.epochs_without_fix;
      return;
    }
    if (lane_hmm && !options.smooth) {
      const LaneRecognition lane = recognise_lane(*context.road, e.position);
      const double sigma =
          std::max(lateral_sigma(*context.road, lane.station_m, e.covariance), 0.05);
      const auto emission = tight::lane_emission(*context.road, lane.offset_m, sigma,
                                                 options.lanes.emission_exponent);
      const auto& belief = lane_hmm->step(last_lane_t ? t - *last_lane_t : 0.0, emission);
      last_lane_t = t;
      const auto best = std::max_element(belief.begin(), belief.end());
      e.lane = static_cast<int>(best - belief.begin());
      e.lane_prob = *best;
    }
    out.push_back(e);
    ++summary.epochs;
  }

  // --- readings --------------------------------------------------------------------------------
  std::optional<Reading> convert(const io::RfidRecord& rfid) {
    const site::Tag* tag = context.tags->find(rfid.tag_id);
    if (tag == nullptr) {
      reject("unknown_tag");
      return std::nullopt;
    }
    Reading r;
    r.reading.p_tag_enu = tag->position_enu;
    const bool have_antennas = context.meta != nullptr && !context.meta->antennas.empty();
    if (have_antennas) {
      if (rfid.antenna < 0 ||
          static_cast<std::size_t>(rfid.antenna) >= context.meta->antennas.size()) {
        reject("unknown_antenna");
        return std::nullopt;
      }
      r.reading.p_antenna_body = context.meta->antennas[static_cast<std::size_t>(rfid.antenna)];
    } else if (rfid.antenna != 0) {
      reject("unknown_antenna");
      return std::nullopt;
    }
    r.reading.r1 = tag->r1.value_or(law.r1);
    r.reading.rssi = rfid.rssi;
    const double implied_m = law.implied_distance(rfid.rssi, r.reading.r1);
    if (!(implied_m <= options.ranging.max_range_m)) {
      ignore("beyond ranging.max_range_m");
      return std::nullopt;
    }
    r.sigma = options.rssi_sigma;
    if (options.ranging.sigma_from_model && context.ranging != nullptr) {
      // σ_rssi = |dh/dd| σ_d at the model's distance for this reading.
      const double d = context.ranging->distance(rfid.rssi);
      const double sigma_d = context.ranging->sigma_distance(rfid.rssi);
      double h = 0.0;
      double slope = 0.0;
      law.evaluate(d, r.reading.r1, h, slope);
      const double sigma = std::abs(slope) * sigma_d;
      if (sigma > 0.0 && std::isfinite(sigma)) r.sigma = sigma;
    }
    return r;
  }

  tight::RowNoise rssi_noise(double sigma) const {
    tight::RowNoise noise;
    noise.sigma = sigma;
    noise.huber_k = options.huber_k;
    noise.gate_nis = gate_nis;
    return noise;
  }
  tight::RowNoise plain_noise(double sigma, bool angle = false) const {
    tight::RowNoise noise;
    noise.sigma = sigma;
    noise.gate_nis = gate_nis;
    noise.angle = angle;
    return noise;
  }

  // One row on every hypothesis; accounting of the event by the committed filter's outcome.
  template <class Predict>
  void update_all(Predict predict, double z, const tight::RowNoise& noise, bool rssi,
                  const char* gated_reason) {
    if (phase == Phase::kSearching) {
      for (Hypothesis& h : bank) {
        refresh_road(h);
        static_cast<void>(h.filter.update(predict(h), z, noise));
      }
      use();
      return;
    }
    Hypothesis& h = bank.front();
    refresh_road(h);
    const tight::RowOutcome outcome = h.filter.update(predict(h), z, noise);
    if (outcome.applied) {
      use();
      if (rssi) h.filter.count_signal();
    } else if (outcome.gated) {
      reject(gated_reason);
    } else {
      reject("filter: non-positive innovation variance");
    }
  }

  void on_rfid(const io::RfidRecord& rfid) {
    const std::optional<Reading> r = convert(rfid);
    if (!r) return;
    advance(rfid.t);
    update_all(
        [&](Hypothesis& h) {
          tight::RssiReading reading = r->reading;
          reading.vehicle_height_m = h.road.height_m;
          return tight::predict_rssi(h.filter.state(), reading, law);
        },
        rfid.rssi, rssi_noise(r->sigma), true, "rssi gated (chi-square)");
  }

  void on_wheel(const io::WheelRecord& record) {
    wheel = record.speed;
    if (!options.use_wheel) {
      ignore("wheel not used by configuration");
      return;
    }
    advance(record.t);
    const bool stopped =
        options.zero_velocity.enabled &&
        std::abs(record.speed) <= options.zero_velocity.wheel_threshold_mps && imu &&
        std::abs(imu->gyro.z()) <= options.zero_velocity.gyro_threshold_radps +
                                       std::abs(bank.front().filter.state()(tight::kGyroBias));
    update_all([](Hypothesis& h) { return tight::predict_wheel(h.filter.state()); }, record.speed,
               plain_noise(options.wheel_sigma_mps), false, "wheel gated (chi-square)");
    if (stopped) {
      // Zero velocity: the speed is 0 and the gyro reads its bias (no event of its own).
      for (Hypothesis& h : bank) {
        static_cast<void>(h.filter.update(tight::predict_speed(h.filter.state()), 0.0,
                                          plain_noise(options.zero_velocity.sigma_mps)));
        tight::RowNoise gyro = plain_noise(options.process_noise.gyro_sigma_radps + 1e-4);
        gyro.gate_nis = 0.0;
        static_cast<void>(
            h.filter.update(tight::predict_gyro_bias(h.filter.state()), imu->gyro.z(), gyro));
      }
    }
  }

  void on_compass(const io::CompassRecord& record) {
    compass = math::wrap_angle(record.yaw);
    if (!options.use_compass) {
      ignore("compass not used by configuration");
      return;
    }
    advance(record.t);
    update_all([](Hypothesis& h) { return tight::predict_compass(h.filter.state()); }, *compass,
               plain_noise(options.compass_sigma_rad, true), false, "compass gated (chi-square)");
  }

  void on_imu(const io::ImuRecord& record) {
    advance(record.t);  // with the previous sample held
    imu = record;
    use();
  }

  // --- starting ---------------------------------------------------------------------------------
  StateMatrix bias_covariance() const {
    StateMatrix P = StateMatrix::Zero();
    const auto& b = options.biases;
    P(tight::kGyroBias, tight::kGyroBias) = b.gyro_bias_sigma_radps * b.gyro_bias_sigma_radps;
    P(tight::kAccelBias, tight::kAccelBias) = b.accel_bias_sigma_mps2 * b.accel_bias_sigma_mps2;
    P(tight::kWheelScale, tight::kWheelScale) = b.wheel_scale_sigma * b.wheel_scale_sigma;
    P(tight::kCompassBias, tight::kCompassBias) =
        b.compass_bias_sigma_rad * b.compass_bias_sigma_rad;
    return P;
  }

  void start_known(double t) {
    const auto& init = options.initial;
    State x = State::Zero();
    x.head<2>() = *init.position;
    double yaw = 0.0;
    if (init.yaw) {
      yaw = *init.yaw;
    } else if (compass) {
      yaw = *compass;
    } else if (context.road != nullptr) {
      yaw = context.road->heading_at(
          context.road->project(Eigen::Vector3d(x(0), x(1), 0.0)).station_m);
    }
    x(tight::kYaw) = math::wrap_angle(yaw);
    x(tight::kSpeed) = init.speed_mps;
    StateMatrix P = bias_covariance();
    P(tight::kPe, tight::kPe) = P(tight::kPn, tight::kPn) =
        init.sigma_position_m * init.sigma_position_m;
    P(tight::kSpeed, tight::kSpeed) = init.sigma_speed_mps * init.sigma_speed_mps;
    P(tight::kYaw, tight::kYaw) = init.sigma_yaw_rad * init.sigma_yaw_rad;
    bank.clear();
    bank.push_back({tight::TightFilter(x, P, options.process_noise), {}});
    t_filter = t;
    phase = Phase::kCommitted;
    commit_time = t;
  }

  // Lays the hypotheses at time t_first from the gathered readings.
  bool start_search(double t_first, const std::vector<io::Event>& window) {
    std::vector<tight::SeedReading> seeds;
    for (const io::Event& event : window) {
      const auto* rfid = std::get_if<io::RfidRecord>(&event);
      if (rfid == nullptr) continue;
      const site::Tag* tag = context.tags->find(rfid->tag_id);
      if (tag == nullptr) continue;
      const double r1 = tag->r1.value_or(law.r1);
      seeds.push_back({tag->position_enu, law.implied_distance(rfid->rssi, r1)});
    }
    tight::StartPriors priors;
    priors.wheel_speed_mps = options.use_wheel ? wheel : std::nullopt;
    priors.compass_yaw_rad = options.use_compass ? compass : std::nullopt;
    const std::vector<tight::StartHypothesis> laid = tight::lay_hypotheses(
        context.road, *context.tags, seeds, priors, options.start, options.ranging.max_range_m);
    if (laid.empty()) return false;
    bank.clear();
    const StateMatrix P_bias = bias_covariance();
    for (const auto& hypothesis : laid) {
      StateMatrix P = P_bias;
      P.topLeftCorner<4, 4>() = hypothesis.P;
      State x = State::Zero();
      x.head<4>() = hypothesis.x;
      bank.push_back({tight::TightFilter(x, P, options.process_noise), {}});
    }
    t_filter = t_first;
    t_search = t_first;
    phase = Phase::kSearching;
    return true;
  }

  // Prunes the bank and commits when one hypothesis dominates its best distinct rival.
  void review(double t) {
    if (phase != Phase::kSearching || bank.empty()) return;
    std::sort(bank.begin(), bank.end(), [](const Hypothesis& a, const Hypothesis& b) {
      return a.filter.log_likelihood() > b.filter.log_likelihood();
    });
    const double best = bank.front().filter.log_likelihood();
    // Drop the hopeless and the duplicates (a worse hypothesis that converged onto a better).
    std::vector<Hypothesis> kept;
    for (Hypothesis& h : bank) {
      if (h.filter.log_likelihood() < best - options.start.prune_log_ratio) break;
      bool duplicate = false;
      for (const Hypothesis& k : kept) {
        const State& a = h.filter.state();
        const State& b = k.filter.state();
        if ((a.head<2>() - b.head<2>()).norm() < 0.25 * options.start.separation_m &&
            std::abs(math::angle_difference(a(tight::kYaw), b(tight::kYaw))) < 0.1 &&
            std::abs(a(tight::kSpeed) - b(tight::kSpeed)) < 0.5) {
          duplicate = true;
          break;
        }
      }
      if (!duplicate) kept.push_back(std::move(h));
    }
    bank = std::move(kept);
    if (t - t_search < options.start.min_time_s) return;
    double rival = -std::numeric_limits<double>::infinity();
    const State& leader = bank.front().filter.state();
    for (std::size_t i = 1; i < bank.size(); ++i) {
      const State& other = bank[i].filter.state();
      const bool distinct =
          (other.head<2>() - leader.head<2>()).norm() >= options.start.separation_m ||
          std::abs(math::angle_difference(other(tight::kYaw), leader(tight::kYaw))) > 0.5;
      if (distinct) {
        rival = bank[i].filter.log_likelihood();
        break;
      }
    }
    if (best - rival >= options.start.commit_log_ratio) {
      bank.erase(bank.begin() + 1, bank.end());
      phase = Phase::kCommitted;
      commit_time = t;
      return;
    }
    if (t - t_search > options.start.max_wait_s) {
      // No hypothesis dominates: begin again from the readings to come (never a wild fix).
      bank.clear();
      phase = Phase::kWaiting;
      ++restarts;
    }
  }
  int restarts = 0;

  // --- the loop -------------------------------------------------------------------------------
  void handle(const io::Event& event, std::vector<Estimate>& out) {
    const double t = io::event_time(event);
    close_epochs(t, false, out);
    if (const auto* imu_record = std::get_if<io::ImuRecord>(&event)) {
      on_imu(*imu_record);
    } else if (const auto* rfid = std::get_if<io::RfidRecord>(&event)) {
      on_rfid(*rfid);
      review(t);
    } else if (const auto* wheel_record = std::get_if<io::WheelRecord>(&event)) {
      on_wheel(*wheel_record);
    } else if (const auto* compass_record = std::get_if<io::CompassRecord>(&event)) {
      on_compass(*compass_record);
    } else {
      // ranges.csv, gnss.csv and odometry.csv (format version 2): not used by tight yet.
      ignore("sensor not used by this method");
    }
  }

  // Before any filter exists: remember the latest sensor values; the first usable reading
  // opens the gathering window.
  void wait(const io::Event& event, std::vector<Estimate>& out) {
    const double t = io::event_time(event);
    close_epochs(t, false, out);
    if (const auto* rfid = std::get_if<io::RfidRecord>(&event)) {
      const site::Tag* tag = context.tags->find(rfid->tag_id);
      const bool antenna_ok = context.meta == nullptr || context.meta->antennas.empty()
                                  ? rfid->antenna == 0
                                  : rfid->antenna >= 0 && static_cast<std::size_t>(rfid->antenna) <
                                                              context.meta->antennas.size();
      if (tag != nullptr && antenna_ok) {
        const double r1 = tag->r1.value_or(law.r1);
        const double implied = law.implied_distance(rfid->rssi, r1);
        if (implied <= options.ranging.max_range_m) {
          phase = Phase::kGathering;
          t_search = t;
          gathered.push_back(event);
          return;
        }
      }
      static_cast<void>(convert(*rfid));  // accounts for it (unknown tag / antenna / range)
      return;
    }
    if (const auto* imu_record = std::get_if<io::ImuRecord>(&event)) imu = *imu_record;
    if (const auto* w = std::get_if<io::WheelRecord>(&event)) wheel = w->speed;
    if (const auto* c = std::get_if<io::CompassRecord>(&event)) compass = math::wrap_angle(c->yaw);
    ignore("before initialisation");
  }

  void process(const io::Event& event, std::vector<Estimate>& out) {
    const double t = io::event_time(event);
    if (const char* reason = song::input_rejection(event, last_t)) {
      reject(reason);
      return;
    }
    last_t = t;
    if (!next_epoch) next_epoch = static_cast<long long>(std::ceil(t * options.output_rate_hz));
    if (phase == Phase::kWaiting && options.initial.position) start_known(t);
    switch (phase) {
      case Phase::kWaiting:
        wait(event, out);
        return;
      case Phase::kGathering:
        gathered.push_back(event);
        if (t - t_search >= options.start.window_s) replay(out);
        return;
      case Phase::kSearching:
      case Phase::kCommitted:
        handle(event, out);
        return;
    }
  }

  void replay(std::vector<Estimate>& out) {
    std::vector<io::Event> events = std::move(gathered);
    gathered.clear();
    const double t_first = io::event_time(events.front());
    if (!start_search(t_first, events)) {
      phase = Phase::kWaiting;
      for (const io::Event& event : events) wait_accounted(event);
      return;
    }
    for (const io::Event& event : events) handle(event, out);
  }

  void wait_accounted(const io::Event& event) {
    if (const auto* rfid = std::get_if<io::RfidRecord>(&event)) {
      if (!convert(*rfid)) return;
    }
    ignore("before initialisation");
  }

  void finish(std::vector<Estimate>& out) {
    if (phase == Phase::kGathering) replay(out);
    if (last_t) close_epochs(*last_t, true, out);
    if ((options.smooth || options.smoother_lag_s > 0.0) && !records.empty()) {
      const std::vector<tight::SmoothedEpoch> smoothed = tight::smooth(records);
      std::vector<Estimate> estimates;
      for (std::size_t k = 0; k < smoothed.size(); ++k) {
        emit(smoothed[k].t, smoothed[k].x, smoothed[k].P, records[k].signals_used, estimates);
      }
      if (options.smooth && lane_hmm) smooth_lanes(estimates);
      out.insert(out.end(), estimates.begin(), estimates.end());
      records.clear();
    }
  }

  void smooth_lanes(std::vector<Estimate>& estimates) const {
    std::vector<double> times;
    std::vector<std::vector<double>> emissions;
    for (const Estimate& e : estimates) {
      const LaneRecognition lane = recognise_lane(*context.road, e.position);
      const double sigma =
          std::max(lateral_sigma(*context.road, lane.station_m, e.covariance), 0.05);
      times.push_back(e.t);
      emissions.push_back(tight::lane_emission(*context.road, lane.offset_m, sigma,
                                               options.lanes.emission_exponent));
    }
    const auto posterior = lane_hmm->smooth(times, emissions);
    for (std::size_t k = 0; k < estimates.size(); ++k) {
      const auto best = std::max_element(posterior[k].begin(), posterior[k].end());
      estimates[k].lane = static_cast<int>(best - posterior[k].begin());
      estimates[k].lane_prob = *best;
    }
  }
};

namespace {

// Refits the log-distance law to the readings against the antenna positions of a smoothed
// track (the M step of the self-calibration EM): least squares of RSSI on −10 log10 d over
// the readings within the law's range, then once more without the residuals beyond 3σ.
// Returns false when fewer than kMinCalibrationReadings remain or the fit is degenerate.
bool refit_law(const std::vector<io::Event>& events, const std::vector<Estimate>& track,
               const EstimatorContext& context, double max_range_m, tight::RssiLaw& law) {
  constexpr std::size_t kMinCalibrationReadings = 50;
  constexpr double kTrimSigmas = 3.0;
  if (track.size() < 2) return false;
  struct Pair {
    double x;  // −10 log10 d
    double y;  // RSSI, own-r1 offset removed
  };
  std::vector<Pair> pairs;
  std::size_t k = 0;
  for (const io::Event& event : events) {
    const auto* rfid = std::get_if<io::RfidRecord>(&event);
    if (rfid == nullptr) continue;
    while (k + 1 < track.size() && track[k + 1].t <= rfid->t) ++k;
    if (k + 1 >= track.size() || rfid->t < track[k].t) continue;
    const site::Tag* tag = context.tags->find(rfid->tag_id);
    if (tag == nullptr) continue;
    Eigen::Vector3d lever = Eigen::Vector3d::Zero();
    if (context.meta != nullptr && !context.meta->antennas.empty()) {
      if (rfid->antenna < 0 ||
          static_cast<std::size_t>(rfid->antenna) >= context.meta->antennas.size()) {
        continue;
      }
      lever = context.meta->antennas[static_cast<std::size_t>(rfid->antenna)];
    }
    const Estimate& a = track[k];
    const Estimate& b = track[k + 1];
    const double f = (rfid->t - a.t) / std::max(b.t - a.t, 1e-9);
    const Eigen::Vector3d p = (1.0 - f) * a.position + f * b.position;
    const double yaw = a.yaw + f * math::angle_difference(b.yaw, a.yaw);
    const Eigen::Vector3d antenna(p.x() + std::cos(yaw) * lever.x() - std::sin(yaw) * lever.y(),
                                  p.y() + std::sin(yaw) * lever.x() + std::cos(yaw) * lever.y(),
                                  p.z() + lever.z());
    const double d = std::max((antenna - tag->position_enu).norm(), law.min_distance_m);
    if (d > max_range_m) continue;
    const double offset = tag->r1 ? *tag->r1 - law.r1 : 0.0;
    pairs.push_back({-10.0 * std::log10(d), rfid->rssi - offset});
  }
  double r1 = 0.0;
  double n = 0.0;
  double sigma = std::numeric_limits<double>::infinity();
  for (int round = 0; round < 2; ++round) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0, count = 0;
    for (const Pair& q : pairs) {
      if (round > 0 && std::abs(q.y - (r1 + n * q.x)) > kTrimSigmas * sigma) continue;
      sx += q.x;
      sy += q.y;
      sxx += q.x * q.x;
      sxy += q.x * q.y;
      ++count;
    }
    const double det = count * sxx - sx * sx;
    if (count < kMinCalibrationReadings || !(det > 0.0)) return false;
    n = (count * sxy - sx * sy) / det;  // y = r1 + n x with x = −10 log10 d
    r1 = (sy - n * sx) / count;
    double ss = 0.0;
    for (const Pair& q : pairs) ss += (q.y - (r1 + n * q.x)) * (q.y - (r1 + n * q.x));
    sigma = std::sqrt(ss / static_cast<double>(pairs.size()));
  }
  if (!(n > 0.0) || !std::isfinite(r1)) return false;
  law.table.clear();
  law.r1 = r1;
  law.exponent = n;
  return true;
}

}  // namespace

TightEstimator::TightEstimator(const EstimatorContext& context, const TightOptions& options)
    : impl_(std::make_unique<Impl>(context, options)), context_(context), options_(options) {}
TightEstimator::~TightEstimator() = default;

void TightEstimator::process(const io::Event& event, std::vector<Estimate>& out) {
  if (options_.self_calibration.passes > 0) events_.push_back(event);
  impl_->process(event, out);
}

void TightEstimator::finish(std::vector<Estimate>& out) {
  if (options_.self_calibration.passes == 0) {
    impl_->finish(out);
    return;
  }
  // E step: the smoothed drive with the current law; M step: refit the law to it.
  std::vector<Estimate> track;
  impl_->finish(track);
  for (int pass = 0; pass < options_.self_calibration.passes; ++pass) {
    tight::RssiLaw law = impl_->law;
    if (!refit_law(events_, track, context_, options_.ranging.max_range_m, law)) break;
    auto next = std::make_unique<Impl>(context_, options_);
    next->law = law;
    std::vector<Estimate> next_track;
    for (const io::Event& event : events_) next->process(event, next_track);
    next->finish(next_track);
    if (next_track.empty()) break;  // the new law found no start: keep the previous pass
    impl_ = std::move(next);
    track = std::move(next_track);
  }
  out.insert(out.end(), track.begin(), track.end());
  events_.clear();
}
const RunSummary& TightEstimator::summary() const { return impl_->summary; }
const tight::RssiLaw& TightEstimator::law() const { return impl_->law; }
const tight::TightFilter* TightEstimator::filter() const {
  return impl_->phase == Impl::Phase::kCommitted && !impl_->bank.empty()
             ? &impl_->bank.front().filter
             : nullptr;
}
std::size_t TightEstimator::hypotheses() const {
  return impl_->phase == Impl::Phase::kSearching ? impl_->bank.size() : 0;
}
std::optional<double> TightEstimator::commit_time() const { return impl_->commit_time; }

std::unique_ptr<Estimator> make_tight_estimator(const EstimatorContext& context,
                                                const YAML::Node& config) {
  return std::make_unique<TightEstimator>(context, TightOptions::from_yaml(config));
}

}  // namespace tagnav::estimators
