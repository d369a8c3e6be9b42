// `tight`: the sensor rows (RSSI, wheel with zero velocity, compass, IMU input) applied to
// every hypothesis, and the road under a hypothesis (height, gradient, surface constraint).
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "tagnav/estimators/tight_linearisation.hpp"
#include "tagnav/geo/road.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/math/angles.hpp"
#include "tagnav/ranging/ranging_model.hpp"
#include "tagnav/site/tag_database.hpp"
#include "tight_impl.hpp"

namespace tagnav::estimators {
namespace {

// The road look-up (height, gradient) of a hypothesis is refreshed after it moved this far.
constexpr double kRoadCacheM = 0.5;
// A gated burst opens a re-search only when some translation of the estimate scores this
// share of lock.scan_log_ratio better than the estimate (TightOptions::Lock): chosen among
// 0 / 0.25 / 0.5 on the tuning seeds 101–105 (default_outliers_5pct_20db, tunnel_curved_2km).
constexpr double kScanVetoShare = 0.25;
// ... and only while the gated rows are below this share of the window's RSSI rows: 3× the
// 5 % of the outlier fault preset (its share fluctuates by ~2 % over a dense drive's ~150 rows
// of 2 s); a lock lost beyond the scan gates far more where readings are sparse.
constexpr double kOutlierRowShare = 0.15;
// A wheel silent for longer than this no longer decides whether the car is stopped [s].
constexpr double kWheelLiveS = 0.5;
// The compass disturbance's key among the filter's shared errors (the tags' are their
// indices in the tag database, far below it).
constexpr std::size_t kCompassDisturbanceId = std::numeric_limits<std::size_t>::max();
// Rows left out by the packet screen (TightOptions::Outliers).
constexpr const char* kRssiPacketOutlier = "rssi outlier within its packet";

double median(std::vector<double> values) {
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  if (values.size() % 2 == 1) return *mid;
  return 0.5 * (*mid + *std::max_element(values.begin(), mid));
}

}  // namespace

void TightEstimator::Impl::refresh_road(Hypothesis& h) {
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
  const Eigen::Vector3d normal = road->normal_at(rc.station_m);
  h.road.frame.origin = road->point_at(rc.station_m, 0.0).head<2>();
  h.road.frame.normal = Eigen::Vector2d(normal.x(), normal.y()).normalized();
}

// The road-surface constraint (TightOptions::RoadConstraint): pseudo-measurements, not
// events, so nothing to account for.
void TightEstimator::Impl::constrain_to_road(Hypothesis& h) {
  const geo::Road* road = context.road;
  if (road == nullptr || !options.road_constraint.enabled) return;
  const State& x = h.filter.state();
  const geo::RoadCoordinates rc = road->project(Eigen::Vector3d(x(0), x(1), h.road.height_m));
  const double limit = std::max(0.5 * road->width_m() - options.road_constraint.margin_m, 0.0);
  const auto offset_row = [&] {
    const Eigen::Vector3d normal = road->normal_at(rc.station_m);
    const Eigen::Vector3d centre = road->point_at(rc.station_m, 0.0);
    tight::ScalarPrediction offset;
    offset.value = normal.x() * (x(0) - centre.x()) + normal.y() * (x(1) - centre.y());
    offset.H(tight::kPe) = normal.x();
    offset.H(tight::kPn) = normal.y();
    return offset;
  };
  tight::RowNoise noise;
  noise.sigma = options.road_constraint.sigma_m;
  noise.pseudo = !options.road_constraint.scored;
  if (options.road_constraint.truncated) {
    // The offset's Gaussian truncated to the road (tight::truncation_row) instead of the clamp
    // row, which sets the lateral σ to <= sigma_m at once however far inside the car may be:
    // on the RFID outage drive (seed 2) it took σ from 0.46 to 0.12 m with the estimate 1.2 m
    // off, which the returning readings then locked onto a wrong fringe (docs/methods/tight.md
    // "Session 14").
    const tight::ScalarPrediction offset = offset_row();
    const double variance = offset.H * h.filter.covariance() * offset.H.transpose();
    if (const auto row = tight::truncation_row(offset.value, variance, limit)) {
      noise.sigma = row->sigma;
      static_cast<void>(h.filter.update(offset, row->z, noise));
    } else if (std::abs(offset.value) > limit) {  // far outside: the clamp row
      static_cast<void>(h.filter.update(offset, std::copysign(limit, offset.value), noise));
    }
  } else if (std::abs(rc.offset_m) > limit) {
    const tight::ScalarPrediction offset = offset_row();
    static_cast<void>(h.filter.update(offset, std::copysign(limit, offset.value), noise));
  }
  if (!(options.road_constraint.heading_sigma_rad > 0.0)) return;
  const double heading = road->heading_at(rc.station_m);
  const double yaw = h.filter.state()(tight::kYaw);
  // The car drives with the stations or against them: the prior is the road's heading that way.
  const bool forward = std::abs(math::angle_difference(yaw, heading)) <= 0.5 * std::numbers::pi;
  if (turning_against_road(h, rc.station_m, forward)) return;
  tight::RowNoise heading_noise;
  heading_noise.sigma = options.road_constraint.heading_sigma_rad;
  heading_noise.angle = true;
  heading_noise.pseudo = !options.road_constraint.scored;
  tight::ScalarPrediction prediction;
  prediction.value = yaw;
  prediction.H(tight::kYaw) = 1.0;
  const double along = forward ? heading : math::wrap_angle(heading + std::numbers::pi);
  static_cast<void>(h.filter.update(prediction, along, heading_noise));
}

// RoadConstraint::heading_release_radps: the committed filter turns against the road (a lane
// change) when the gyro's yaw rate, less its bias and the road's own turn at the filter's
// speed, exceeds the threshold; the heading prior stays out until heading_release_s after.
// The search's hypotheses keep the prior (their heading is what the prior helps to find).
// `forward`: the car drives with the stations. Records the turn's time (turned_t).
bool TightEstimator::Impl::turning_against_road(const Hypothesis& h, double station_m,
                                                bool forward) {
  const TightOptions::RoadConstraint& c = options.road_constraint;
  if (!(c.heading_release_radps > 0.0) || phase != Phase::kCommitted || &h != &bank.front() ||
      !imu || t_filter - imu->t > options.imu_timeout_s) {
    return false;
  }
  const State& x = h.filter.state();
  // The road's own turn as the car drives it: against the stations the curvature turns the
  // other way.
  const double road_rate =
      (forward ? 1.0 : -1.0) * context.road->curvature_at(station_m) * x(tight::kSpeed);
  if (std::abs(imu->gyro.z() - x(tight::kGyroBias) - road_rate) > c.heading_release_radps) {
    turned_t = t_filter;
  }
  return t_filter - turned_t <= c.heading_release_s;
}

tight::ImuInput TightEstimator::Impl::input_for(Hypothesis& h) {
  tight::ImuInput u;
  if (!imu || t_filter - imu->t > options.imu_timeout_s) {
    // No IMU: the odometry's yaw rate turns the car (it has no gyro bias: b_g stays at its
    // prior, unobserved), no acceleration input.
    if (odometry && t_filter - odometry->t <= options.imu_timeout_s) {
      u.yaw_rate_radps = odometry->yaw_rate_rad_s + h.filter.state()(tight::kGyroBias);
    }
    return u;
  }
  u.yaw_rate_radps = imu->gyro.z();
  u.accel_x_mps2 = imu->accel.x();
  if (context.road != nullptr) {
    refresh_road(h);
    const double along = std::cos(h.filter.state()(tight::kYaw) - h.road.heading_rad);
    u.pitch_rad = std::atan(h.road.gradient * along);
  }
  return u;
}

void TightEstimator::Impl::advance(double t) {
  if (t <= t_filter) return;
  for (Hypothesis& h : bank) {
    const tight::ImuInput u = input_for(h);
    h.filter.predict(u, t - t_filter);
  }
  t_filter = t;
}

std::optional<TightEstimator::Impl::Reading> TightEstimator::Impl::convert(
    const io::RfidRecord& rfid) {
  const site::Tag* tag = context.tags->find(rfid.tag_id);
  if (tag == nullptr) {
    reject(reasons::kUnknownTag);
    return std::nullopt;
  }
  Reading r;
  r.reading.p_tag_enu = tag->position_enu;
  const bool have_antennas = context.meta != nullptr && !context.meta->antennas.empty();
  if (have_antennas) {
    if (rfid.antenna < 0 ||
        static_cast<std::size_t>(rfid.antenna) >= context.meta->antennas.size()) {
      reject(reasons::kUnknownAntenna);
      return std::nullopt;
    }
    r.reading.p_antenna_body = context.meta->antennas[static_cast<std::size_t>(rfid.antenna)];
  } else if (rfid.antenna != 0) {
    reject(reasons::kUnknownAntenna);
    return std::nullopt;
  }
  // The distance law (range limit, start seeds, σ from the model) keeps its own r1; the
  // image law has its own free-space r1.
  const double law_r1 = tag->r1.value_or(law.r1);
  r.reading.r1 = image ? tag->r1.value_or(image->r1) : law_r1;
  r.tag_index = static_cast<std::size_t>(tag - context.tags->tags().data());
  r.reading.rssi = rfid.rssi;
  const double implied_m = law.implied_distance(rfid.rssi, law_r1);
  if (!(implied_m <= options.ranging.max_range_m)) {
    ignore(reasons::kBeyondMaxRange);
    return std::nullopt;
  }
  r.sigma = options.rssi_sigma;
  if (options.ranging.sigma_from_model && context.ranging != nullptr) {
    // σ_rssi = |dh/dd| σ_d at the model's distance for this reading.
    const double d = context.ranging->distance(rfid.rssi);
    const double sigma_d = context.ranging->sigma_distance(rfid.rssi);
    double h = 0.0;
    double slope = 0.0;
    law.evaluate(d, law_r1, h, slope);
    const double sigma = std::abs(slope) * sigma_d;
    if (sigma > 0.0 && std::isfinite(sigma)) r.sigma = sigma;
  }
  const TightOptions::Correlated& c = options.correlated;
  if (c.split && c.tag_sigma > 0.0) {
    // The part of the reading's variance the tag's offset takes (floored: fading stays).
    r.sigma = std::sqrt(
        std::max(r.sigma * r.sigma - c.tag_sigma * c.tag_sigma, 0.25 * r.sigma * r.sigma));
  }
  return r;
}

tight::TightFilter TightEstimator::Impl::make_filter(const State& x, const StateMatrix& P) const {
  tight::TightFilter filter(x, P, options.process_noise);
  filter.set_track_lag(options.smooth || options.smoother_lag_s > 0.0);
  return filter;
}

// The tag's RSSI offset (TightOptions::Correlated): its own r(1) error and the law's model
// error at its geometry are in every antenna's reading of the tag and in its next packets
// (docs/simulator.md: r1_i = r1 + σ_r1 e_i, common to the tag's links), so its readings are
// not independent evidence of the position; as independent rows the filter over-counted the
// along-track information and certified a wrong wheel scale (docs/methods/tight.md
// "Session 9").
std::optional<tight::SharedError> TightEstimator::Impl::shared_error(const Reading& r) const {
  const TightOptions::Correlated& c = options.correlated;
  if (!(c.tag_sigma > 0.0) || (!c.searching && phase != Phase::kCommitted)) return std::nullopt;
  tight::SharedError error;
  error.id = r.tag_index;
  error.variance = c.tag_sigma * c.tag_sigma;
  error.decorrelation_m = c.tag_decorrelation_m;
  error.forget_m = c.forget_m;
  return error;
}

// The compass's error fixed to the structure (TightOptions::CompassDisturbance): one value
// for the readings of a stretch of road, so ten a second are not ten independent headings.
std::optional<tight::SharedError> TightEstimator::Impl::compass_error() const {
  const TightOptions::CompassDisturbance& d = options.compass_disturbance;
  if (!(d.sigma_rad > 0.0)) return std::nullopt;
  tight::SharedError error;
  error.id = kCompassDisturbanceId;
  error.variance = d.sigma_rad * d.sigma_rad;
  error.decorrelation_m = d.decorrelation_m;
  // Readings come every few metres at most: kept while the car passes ten lengths without
  // one (a compass silent longer starts a fresh, independent disturbance).
  error.forget_m = 10.0 * d.decorrelation_m;
  return error;
}

tight::RowNoise TightEstimator::Impl::rssi_noise(double sigma) const {
  tight::RowNoise noise;
  noise.sigma = sigma;
  noise.huber_k = options.huber_k;
  noise.gate_nis = gate_nis;
  return noise;
}

tight::RowNoise TightEstimator::Impl::plain_noise(double sigma, bool angle) const {
  tight::RowNoise noise;
  noise.sigma = sigma;
  noise.gate_nis = gate_nis;
  noise.angle = angle;
  return noise;
}

// One row on every hypothesis; accounting of the event by the committed filter's outcome.
template <class Predict>
void TightEstimator::Impl::update_all(Predict predict, double z, const tight::RowNoise& noise,
                                      bool rssi, const char* gated_reason,
                                      const tight::SharedError* shared) {
  if (phase == Phase::kSearching) {
    const double widen2 = rssi ? options.start.widen_m * options.start.widen_m : 0.0;
    for (Hypothesis& h : bank) {
      refresh_road(h);
      const tight::ScalarPrediction prediction = predict(h);
      tight::RowNoise scored = noise;
      if (widen2 > 0.0) {
        // The prediction's change across a grid cell (TightOptions::Start::widen_m).
        const double g2 = prediction.H(tight::kPe) * prediction.H(tight::kPe) +
                          prediction.H(tight::kPn) * prediction.H(tight::kPn);
        scored.sigma = std::sqrt(noise.sigma * noise.sigma + g2 * widen2);
      }
      static_cast<void>(h.filter.update(prediction, z, scored, shared));
    }
    use();
    return;
  }
  Hypothesis& h = bank.front();
  refresh_road(h);
  const tight::RowOutcome outcome = h.filter.update(predict(h), z, noise, shared);
  // The window's rows count only for the lock monitor (the scan's veto, the learnt share).
  if (rssi && options.lock.max_gated > 0 &&
      (options.lock.scan_along_m > 0.0 || options.lock.learn_outlier_share)) {
    row_times.push_back(t_filter);
    while (t_filter - row_times.front() > options.lock.window_s) row_times.pop_front();
  }
  if (outcome.applied) {
    use();
    if (rssi) h.filter.count_signal();
  } else if (outcome.gated) {
    reject(gated_reason);
    if (rssi) watch_lock();
  } else {
    reject(reasons::kInnovationNotPositiveDefinite);
  }
  // The scale bank's other members (Start::scale_bank_step) take every row too, and after
  // an RSSI row the bank is reviewed (the accounting is the output's, above).
  for (std::size_t i = 1; i < bank.size(); ++i) {
    refresh_road(bank[i]);
    static_cast<void>(bank[i].filter.update(predict(bank[i]), z, noise, shared));
  }
  if (rssi && bank.size() > 1) {
    if (options.start.offset_bank_m > 0.0) {
      review_offset_bank();
    } else {
      review_scale_bank();
    }
  }
}

// The fringe scan (TightOptions::Lock::scan_*): a filter that slid onto a wrong interference
// fringe (λ/2 along the tunnel) or tag period is as sure of itself as one on the right track,
// and its gated count is no better a sign of it than 5 % outliers are (both gate bursts of
// readings far stronger than predicted). The likelihood at fixed translations of the track
// tells them apart: an outlier costs every offset about the same (gated, or Huber-weighted
// at its large residual), a wrong lock makes one offset's cost fall steadily below the
// estimate's.
template <class PredictAt>
void TightEstimator::Impl::scan_lock(Hypothesis& h, PredictAt predict_at, double z,
                                     const tight::RowNoise& noise) {
  const TightOptions::Lock& lock = options.lock;
  if (scan_offsets.empty()) {
    const int along = static_cast<int>(std::floor(lock.scan_along_m / lock.scan_step_m + 1e-9));
    const int across = static_cast<int>(std::floor(lock.scan_lateral_m / lock.scan_step_m + 1e-9));
    scan_offsets.emplace_back(0.0, 0.0);
    for (int j = -across; j <= across; ++j) {
      for (int i = -along; i <= along; ++i) {
        if (i != 0 || j != 0) scan_offsets.emplace_back(i * lock.scan_step_m, j * lock.scan_step_m);
      }
    }
  }
  if (scan_commit != commit_time) {  // a new commit: its own evidence
    scan_commit = commit_time;
    scan_cost.assign(scan_offsets.size(), 0.0);
    scan_since = scan_t = t_filter;
  }
  if (++scan_count % lock.scan_every != 0) return;
  if (lock.scan_above_m > 0.0 && !(tight::largest_position_variance(h.filter.covariance()) >
                                   lock.scan_above_m * lock.scan_above_m)) {
    return;
  }
  refresh_road(h);
  const State& x = h.filter.state();
  const tight::ScalarPrediction centre = predict_at(x, h.road);
  const Eigen::Matrix<double, tight::kStateDim, 1> PHt =
      h.filter.covariance() * centre.H.transpose();
  const double S = centre.H.dot(PHt) + noise.sigma * noise.sigma;
  if (!(S > 0.0) || !std::isfinite(S)) return;
  const double inv_sigma = 1.0 / std::sqrt(S);
  const double k = noise.huber_k;
  const double cap =
      noise.gate_nis > 0.0 ? 0.5 * noise.gate_nis : std::numeric_limits<double>::infinity();
  // Huber's ρ of the normalised residual, a gated row costing the gate (as the start scores).
  auto cost = [&](double e) {
    const double a = std::abs(e);
    const double rho = (k > 0.0 && a > k) ? k * a - 0.5 * k * k : 0.5 * a * a;
    return std::min(rho, cap);
  };
  // Evidence older than scan_time_s fades: the offsets follow the estimate, whose own
  // corrections make old residuals stale.
  const double forget = std::exp(-(t_filter - scan_t) / lock.scan_time_s);
  scan_t = t_filter;
  const Eigen::Vector2d along(h.road.frame.normal.y(), -h.road.frame.normal.x());
  const Eigen::Vector2d& across = h.road.frame.normal;
  std::size_t best = 0;
  for (std::size_t j = 0; j < scan_offsets.size(); ++j) {
    double e = (z - centre.value) * inv_sigma;
    if (j > 0) {
      State shifted = x;
      shifted.head<2>() += scan_offsets[j].x() * along + scan_offsets[j].y() * across;
      e = (z - predict_at(shifted, h.road).value) * inv_sigma;
    }
    scan_cost[j] = forget * scan_cost[j] + cost(e);
    if (scan_cost[j] < scan_cost[best]) best = j;
  }
  if (best == 0 || t_filter - scan_since < lock.scan_time_s ||
      scan_cost[0] - scan_cost[best] < lock.scan_log_ratio) {
    return;
  }
  // Position only: a wrong fringe or tag period is a translation of the track.
  h.filter.shift_position(scan_offsets[best].x() * along + scan_offsets[best].y() * across,
                          lock.scan_regress);
  scan_cost.assign(scan_offsets.size(), 0.0);
  scan_since = t_filter;
  gated_times.clear();
  ++scan_shifts;
}

void TightEstimator::Impl::on_rfid(const io::RfidRecord& rfid) {
  const std::optional<Reading> r = convert(rfid);
  if (r) apply_rssi(*r, rfid);
}

auto TightEstimator::Impl::rssi_prediction(const Reading& r) {
  // P (optional): the filter's covariance, for the fringe-averaged law
  // (TightOptions::Image::fringe_averaging); null = the coherent law.
  return [this, &r](const State& x, const RoadInfo& road, const StateMatrix* P = nullptr) {
    tight::RssiReading reading = r.reading;
    reading.vehicle_height_m = road.height_m;
    if (image) {
      const TagRoad& tag = tag_road[r.tag_index];
      tight::ImageReading link{reading, tag.offset_m, tag.height_m, road.frame};
      if (P != nullptr) {
        const std::array<int, 3> index{tight::kPe, tight::kPn, tight::kYaw};
        link.state_covariance = (*P)(index, index);
        link.fringe_variance = phase != Phase::kCommitted && options.start.fringe_variance;
      }
      return tight::predict_rssi_image(x, link, *image);
    }
    return tight::predict_rssi(x, reading, law);
  };
}

void TightEstimator::Impl::apply_rssi(const Reading& r, const io::RfidRecord& rfid) {
  if (phase == Phase::kCommitted && options.lock.outage_s > 0.0 && last_rssi_t &&
      rfid.t - *last_rssi_t > options.lock.outage_s && context.road != nullptr) {
    lost_lock = true;         // the first reading after an RFID outage: search again around here
    trip_burst = {0.0, 0.0};  // no burst: nothing to learn if the held filter is kept
  }
  last_rssi_t = rfid.t;
  last_tag = rfid.tag_id;
  if (stationary && phase == Phase::kCommitted && options.zero_velocity.hold_rssi) {
    // While stopped the position is held: a stationary link keeps its shadowing (its
    // correlation exp(−Δd / d_c) is 1 at Δd = 0), so its repeated readings are one draw,
    // not independent evidence, and as rows they walk the position by that draw.
    ignore(reasons::kRssiWhileStopped);
    return;
  }
  advance(rfid.t);
  const auto predict_at = rssi_prediction(r);
  const tight::RowNoise noise = rssi_noise(r.sigma);
  if (phase == Phase::kCommitted && options.lock.scan_along_m > 0.0 && context.road != nullptr) {
    scan_lock(bank.front(), predict_at, rfid.rssi, noise);
  }
  const std::optional<tight::SharedError> shared = shared_error(r);
  const bool average = image && options.image.fringe_averaging &&
                       (phase == Phase::kCommitted || options.start.fringe_averaging);
  const TightOptions::Linearisation& linearisation = options.linearisation;
  update_all(
      [&](Hypothesis& h) {
        const State& x = h.filter.state();
        const StateMatrix& P = h.filter.covariance();
        const StateMatrix* averaged_over = average ? &P : nullptr;
        const tight::ScalarPrediction first = predict_at(x, h.road, averaged_over);
        // Not over the coherent image law: its fringes (λ/2) are finer than the sigma
        // points' spacing, so their regression would alias; the averaged law is smooth there.
        if (!linearisation.sigma_points || phase != Phase::kCommitted || (image && !average) ||
            !(tight::largest_position_variance(P) >
              linearisation.above_m * linearisation.above_m)) {
          return first;
        }
        ++linearised_rows;
        return tight::linearise_over_position(x, P, first, [&](const State& point) {
          return predict_at(point, h.road, averaged_over);
        });
      },
      rfid.rssi, noise, true, reasons::kRssiGated, shared ? &*shared : nullptr);
}

// The packet screen (TightOptions::Outliers): the antennas of one transmission read the same
// tag at the same time, so on the right track their residuals agree up to each link's
// fading; a +20 dB outlier is one antenna's reading, independent of the others, while a
// filter on a wrong fringe or tag period mispredicts the links together (the median moves
// and nothing is screened: the lock monitor sees it). A row whose normalised residual lies
// more than packet_sigma from the packet's median, among at least min_rows rows of which the
// majority agree, is left out before it can pull the filter or trip the lock monitor.
void TightEstimator::Impl::flush_packet() {
  if (packet.empty()) return;
  std::vector<io::RfidRecord> rows = std::move(packet);
  packet.clear();
  std::vector<std::optional<Reading>> readings;
  readings.reserve(rows.size());
  for (const io::RfidRecord& rfid : rows) readings.push_back(convert(rfid));
  std::vector<bool> outlier(rows.size(), false);
  const TightOptions::Outliers& o = options.outliers;
  if (phase == Phase::kCommitted && !(stationary && options.zero_velocity.hold_rssi)) {
    advance(rows.front().t);
    Hypothesis& h = bank.front();
    refresh_road(h);
    const State& x = h.filter.state();
    const StateMatrix& P = h.filter.covariance();
    std::vector<double> e(rows.size(), std::numeric_limits<double>::quiet_NaN());
    std::vector<double> valid;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      if (!readings[i]) continue;
      const tight::ScalarPrediction prediction = rssi_prediction(*readings[i])(x, h.road);
      const double S =
          prediction.H.dot(P * prediction.H.transpose()) + readings[i]->sigma * readings[i]->sigma;
      if (!(S > 0.0) || !std::isfinite(prediction.value)) continue;
      e[i] = (rows[i].rssi - prediction.value) / std::sqrt(S);
      valid.push_back(e[i]);
    }
    if (static_cast<int>(valid.size()) >= o.min_rows) {
      const double centre = median(valid);
      std::size_t far = 0;
      for (std::size_t i = 0; i < rows.size(); ++i) {
        outlier[i] = std::isfinite(e[i]) && std::abs(e[i] - centre) > o.packet_sigma;
        if (outlier[i]) ++far;
      }
      // No majority agrees: the packet as a whole is off (a wrong lock), nothing is screened.
      if (2 * far >= valid.size()) std::fill(outlier.begin(), outlier.end(), false);
    }
  }
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (!readings[i]) continue;
    if (outlier[i]) {
      reject(kRssiPacketOutlier);
    } else {
      apply_rssi(*readings[i], rows[i]);
    }
    if (lost_lock && phase == Phase::kCommitted) relocalise(rows[i].t);
    review(rows[i].t);
  }
}

void TightEstimator::Impl::on_wheel(const io::WheelRecord& record) {
  wheel = record.speed;
  if (!options.use_wheel) {
    ignore(reasons::kWheelOff);
    return;
  }
  advance(record.t);
  const bool stopped =
      options.zero_velocity.enabled &&
      std::abs(record.speed) <= options.zero_velocity.wheel_threshold_mps && imu &&
      std::abs(imu->gyro.z()) <= options.zero_velocity.gyro_threshold_radps +
                                     std::abs(bank.front().filter.state()(tight::kGyroBias));
  update_all([](Hypothesis& h) { return tight::predict_wheel(h.filter.state()); }, record.speed,
             plain_noise(options.wheel_sigma_mps), false, reasons::kWheelGated);
  wheel_t = record.t;
  stationary = stopped;
  if (stopped) {
    for (Hypothesis& h : bank) zero_velocity(h);
  }
}

// Zero velocity: the speed is 0 and the gyro reads its bias (no event of its own).
void TightEstimator::Impl::zero_velocity(Hypothesis& h) {
  static_cast<void>(h.filter.update(tight::predict_speed(h.filter.state()), 0.0,
                                    plain_noise(options.zero_velocity.sigma_mps)));
  if (!imu) return;  // odometry only: no gyro to read its bias from
  tight::RowNoise gyro = plain_noise(options.process_noise.gyro_sigma_radps + 1e-4);
  gyro.gate_nis = 0.0;
  static_cast<void>(
      h.filter.update(tight::predict_gyro_bias(h.filter.state()), imu->gyro.z(), gyro));
}

void TightEstimator::Impl::on_compass(const io::CompassRecord& record) {
  compass = math::wrap_angle(record.yaw);
  if (!options.use_compass) {
    ignore(reasons::kCompassOff);
    return;
  }
  advance(record.t);
  const std::optional<tight::SharedError> disturbance = compass_error();
  update_all([](Hypothesis& h) { return tight::predict_compass(h.filter.state()); }, *compass,
             plain_noise(options.compass_sigma_rad, true), false, reasons::kCompassGated,
             disturbance ? &*disturbance : nullptr);
}

void TightEstimator::Impl::on_imu(const io::ImuRecord& record) {
  advance(record.t);  // with the previous sample held
  imu = record;
  use();
  detect_stillness(record);
}

// Without a live wheel (none, switched off, or silent for kWheelLiveS), a stop is told from
// the IMU and the state (TightOptions::ZeroVelocity::imu_detector): a quiet IMU alone is also
// a constant-speed cruise, but a road vehicle does not cruise below imu_speed_mps, so a
// low estimated speed with the window's mean specific force and yaw rate at their bias
// (and gravity on the grade) is a stop. It is left as soon as the mean moves off.
void TightEstimator::Impl::detect_stillness(const io::ImuRecord& record) {
  const TightOptions::ZeroVelocity& z = options.zero_velocity;
  still_window.push_back({record.t, record.accel.x(), record.gyro.z()});
  while (!still_window.empty() && record.t - still_window.front().t > z.imu_window_s) {
    still_window.pop_front();
  }
  const bool wheel_live = options.use_wheel && wheel_t && record.t - *wheel_t <= kWheelLiveS;
  if (wheel_live) return;  // on_wheel decides
  stationary = false;
  if (!z.enabled || !z.imu_detector || phase != Phase::kCommitted || bank.empty()) return;
  if (record.t - still_window.front().t < 0.8 * z.imu_window_s) return;
  Hypothesis& h = bank.front();
  const State& x = h.filter.state();
  if (!(std::abs(x(tight::kSpeed)) < z.imu_speed_mps)) return;
  double accel = 0.0;
  double gyro = 0.0;
  for (const StillSample& s : still_window) {
    accel += s.accel_x_mps2;
    gyro += s.gyro_z_radps;
  }
  accel /= static_cast<double>(still_window.size());
  gyro /= static_cast<double>(still_window.size());
  const double pitch = input_for(h).pitch_rad;
  const double specific = accel - x(tight::kAccelBias) - tight::kGravity * std::sin(pitch);
  if (std::abs(specific) > z.imu_accel_mps2) return;
  if (std::abs(gyro - x(tight::kGyroBias)) > z.gyro_threshold_radps) return;
  stationary = true;
  zero_velocity(h);
}

// The lock monitor (TightOptions::Lock): a filter on the right track gates almost no RSSI
// reading (1–3 in a whole demo drive); one that slid onto a wrong interference fringe or tag
// period gates them in bursts (20–240). max_gated within window_s => search again.
void TightEstimator::Impl::watch_lock() {
  const TightOptions::Lock& lock = options.lock;
  if (lock.max_gated <= 0) return;
  gated_times.push_back(t_filter);
  while (!gated_times.empty() && t_filter - gated_times.front() > lock.window_s) {
    gated_times.pop_front();
  }
  const auto gated = static_cast<double>(gated_times.size());
  const auto rows = static_cast<double>(row_times.size());
  if (outlier_share) {
    // A channel that gates this share of its rows on the right track (its outliers): a lost
    // lock is a burst beyond it (three binomial σ above the expected count).
    const double expected = *outlier_share * rows;
    if (gated <= expected + 3.0 * std::sqrt(expected * (1.0 - *outlier_share))) return;
  }
  if (commit_time && t_filter - *commit_time >= lock.window_s &&
      gated >= static_cast<double>(lock.max_gated)) {
    // With the fringe scan on, a burst that no translation of the estimate explains better
    // (by a quarter of the scan's own margin) and that is a small share of the rows is
    // outliers (they cost every offset alike), not a lost lock; a lock lost beyond the
    // scan's reach gates most rows (3 of the ~8 of 2 s in S's tunnels).
    const bool scanned = lock.scan_veto && !scan_cost.empty() && scan_commit == commit_time;
    if (scanned && gated < kOutlierRowShare * rows &&
        scan_cost.front() - *std::min_element(scan_cost.begin(), scan_cost.end()) <
            kScanVetoShare * lock.scan_log_ratio) {
      return;
    }
    lost_lock = true;
    trip_burst = {gated, rows};
  }
}

// A GNSS fix: two position rows on the vehicle centre (east, north), one event. While
// searching they score every hypothesis; committed, the event is used when either row was
// applied and rejected when both were gated.
void TightEstimator::Impl::on_gnss(const io::GnssRecord& fix) {
  if (!options.use_gnss) {
    ignore(reasons::kGnssOff);
    return;
  }
  advance(fix.t);
  const double sigma = fix.sigma_h_m > 0.0 ? fix.sigma_h_m : options.gnss_sigma_m;
  const tight::RowNoise noise = plain_noise(sigma);
  bool applied = false;
  bool gated = false;
  for (Hypothesis& h : bank) {
    for (int axis : {tight::kPe, tight::kPn}) {
      tight::ScalarPrediction p;
      p.value = h.filter.state()(axis);
      p.H(axis) = 1.0;
      const tight::RowOutcome outcome = h.filter.update(p, fix.position(axis), noise);
      applied = applied || outcome.applied;
      gated = gated || outcome.gated;
    }
  }
  if (applied || phase == Phase::kSearching) {
    use();
  } else if (gated) {
    reject(reasons::kGnssGated);
  } else {
    reject(reasons::kInnovationNotPositiveDefinite);
  }
}

void TightEstimator::Impl::on_odometry(const io::OdometryRecord& record) {
  if (!options.use_odometry) {
    ignore(reasons::kOdometryOff);
    return;
  }
  advance(record.t);  // with the previous input held
  odometry = record;
  wheel = record.speed_mps;
  update_all([](Hypothesis& h) { return tight::predict_wheel(h.filter.state()); }, record.speed_mps,
             plain_noise(options.wheel_sigma_mps), false, reasons::kOdometryGated);
  const bool imu_live = imu && record.t - imu->t <= options.imu_timeout_s;
  if (imu_live) return;  // the IMU and wheel decide standstill
  stationary = options.zero_velocity.enabled &&
               std::abs(record.speed_mps) <= options.zero_velocity.wheel_threshold_mps &&
               std::abs(record.yaw_rate_rad_s) <= options.zero_velocity.gyro_threshold_radps;
  if (stationary) {
    for (Hypothesis& h : bank) zero_velocity(h);
  }
}

void TightEstimator::Impl::on_range(const io::RangeRecord& record) {
  if (!options.use_ranges) {
    ignore(reasons::kRangesOff);
    return;
  }
  const site::Tag* tag = context.tags->find(record.tag_id);
  if (tag == nullptr) {
    reject(reasons::kUnknownTag);
    return;
  }
  tight::RssiReading reading;
  reading.p_tag_enu = tag->position_enu;
  const bool have_antennas = context.meta != nullptr && !context.meta->antennas.empty();
  if (have_antennas) {
    if (record.antenna < 0 ||
        static_cast<std::size_t>(record.antenna) >= context.meta->antennas.size()) {
      reject(reasons::kUnknownAntenna);
      return;
    }
    reading.p_antenna_body = context.meta->antennas[static_cast<std::size_t>(record.antenna)];
  } else if (record.antenna != 0) {
    reject(reasons::kUnknownAntenna);
    return;
  }
  advance(record.t);
  const double sigma = record.sigma_m > 0.0 ? record.sigma_m : options.range_sigma_m;
  update_all(
      [&](Hypothesis& h) {
        tight::RssiReading r = reading;
        r.vehicle_height_m = h.road.height_m;
        return tight::predict_range(h.filter.state(), r);
      },
      record.range_m, rssi_noise(sigma), true, reasons::kRangeGated);
}

}  // namespace tagnav::estimators
