// The `tight` method on the event pipeline (docs/methods/tight.md): the phases (waiting,
// gathering, searching, committed), epochs, smoothing and lanes, and the public estimator;
// the time and value checks, the reorder window and the epoch schedule are the pipeline's.
// The Impl's other members are defined by concept beside it: sensor rows and the road in
// tight_sensors.cpp, the start in tight_search.cpp, the self-calibration re-runs in
// tight_self_calibration.cpp; the models in tight_model.cpp / tight_image.cpp, the filter in
// tight_filter.cpp, the start grid in tight_start.cpp.
#include "tagnav/estimators/tight.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <string>
#include <variant>

#include "tagnav/core/error.hpp"
#include "tagnav/estimators/lane_recognition.hpp"
#include "tagnav/estimators/tight_smoother.hpp"
#include "tagnav/geo/road.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/math/angles.hpp"
#include "tagnav/math/chi_square.hpp"
#include "tagnav/ranging/ranging_model.hpp"
#include "tagnav/site/tag_database.hpp"
#include "tight_impl.hpp"

namespace tagnav::estimators {
namespace {

using tight::State;
using tight::StateMatrix;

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

TightEstimator::Impl::Impl(TightEstimator* pipeline, const EstimatorContext& c,
                           const TightOptions& o)
    : owner(pipeline), context(c), options(o) {
  options.validate();
  if (context.tags == nullptr) {
    throw Error("tags.csv", 0, "tag_id", "the tight method needs the tag database");
  }
  if (context.meta != nullptr && context.meta->imu.present && context.meta->imu.rate_hz > 0.0) {
    options.process_noise.imu_rate_hz = context.meta->imu.rate_hz;
  }
  if (options.rssi_sigma == 0.0) {
    const bool dbm = context.meta == nullptr || context.meta->rssi_unit == io::RssiUnit::kDbm;
    options.rssi_sigma = dbm ? kDefaultRssiSigmaDb : kDefaultRssiSigma255;
  }
  resolve_law();
  resolve_image();
  if (options.gate_probability > 0.0) {
    gate_nis = math::chi_square_quantile(options.gate_probability, 1.0);
  }
  if (context.road != nullptr && options.lanes.enabled) {
    lane_hmm.emplace(context.road->lane_count(), options.lanes.change_rate_per_s);
  }
}

// Config r1 / exponent: the log-distance law; else a ranging model's forward map; else
// T Table V / eq. (1) on dBm data. Non-dBm data without either is an error.
void TightEstimator::Impl::resolve_law() {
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
  // Without a tag map no reading can be used, so none needs a law (a GNSS / IMU-only drive
  // in a dataset whose RSSI unit is 0–255 is not refused; the Song methods do the same).
  if (!dbm && !tags.empty() &&
      (!options.ranging.exponent || (!options.ranging.r1 && !every_tag_has_r1))) {
    throw Error("dataset.yaml", 0, "rssi_unit",
                "RSSI is not in dBm, so the default law (r1 = -70 dBm at 1 m, n = 2) does not "
                "apply: give ranging: {r1: ..., exponent: ...} in the dataset's RSSI unit in "
                "--config, or a ranging model (--ranging MODEL.txt)");
  }
  law.r1 = options.ranging.r1.value_or(kDefaultR1Dbm);
  law.exponent = options.ranging.exponent.value_or(kDefaultExponent);
}

void TightEstimator::Impl::resolve_image() {
  if (!options.image.frequency_mhz) return;
  if (context.road == nullptr) {
    throw Error("dataset.yaml", 0, "road",
                "image.frequency_mhz needs the road: the image law takes the tunnel "
                "cross-section (width, height_m) from it");
  }
  const TightOptions::Image& o = options.image;
  tight::ImageLaw l;
  l.width_m = o.width_m.value_or(context.road->width_m());
  l.height_m = o.height_m.value_or(context.road->spec().height_m);
  l.wall_reflection = o.wall_reflection;
  l.floor_reflection = o.floor_reflection;
  l.ceiling_reflection = o.ceiling_reflection;
  l.max_order = o.max_order;
  l.frequency_hz = *o.frequency_mhz * 1e6;
  l.r1 = options.ranging.r1.value_or(kDefaultR1Dbm);
  l.units_per_db = o.units_per_db;
  l.validate();
  image = l;
  for (const site::Tag& tag : context.tags->tags()) {
    const geo::RoadCoordinates rc = context.road->project(tag.position_enu);
    tag_road.push_back({rc.offset_m, rc.height_m});
  }
}

void TightEstimator::Impl::epoch(double t, std::vector<Estimate>& out) {
  flush_packet();  // a held transmission is at or before t
  switch (phase) {
    case Phase::kGathering:
      gathered.push_back({true, t, {}});  // closed by the replay, after the events before t
      return;
    case Phase::kWaiting:
      owner->publish(std::nullopt, out);
      return;
    case Phase::kSearching:
      owner->publish(std::nullopt, out);
      advance(t);
      for (Hypothesis& h : bank) constrain_to_road(h);
      for (Hypothesis& h : bank) static_cast<void>(h.filter.close_epoch(t));
      return;
    case Phase::kCommitted:
      advance(t);
      for (std::size_t i = 1; i < bank.size(); ++i) {  // the scale bank (Start::scale_bank_step)
        constrain_to_road(bank[i]);
        bank[i].filter.repair();
        static_cast<void>(bank[i].filter.close_epoch(t));
      }
      constrain_to_road(bank.front());
      bank.front().filter.repair();
      on_record(bank.front().filter.close_epoch(t), out);
      return;
  }
}

void TightEstimator::Impl::on_record(const tight::EpochRecord& record, std::vector<Estimate>& out) {
  if (options.smooth) {
    records.push_back(record);
    return;
  }
  if (options.smoother_lag_s > 0.0) {
    records.push_back(record);
    while (!records.empty() && record.t - records.front().t >= options.smoother_lag_s - 1e-9) {
      const std::vector<tight::SmoothedEpoch> smoothed = tight::smooth(records);
      emit(smoothed.front().t, smoothed.front().x, smoothed.front().P, records.front().signals_used,
           out);
      records.erase(records.begin());
    }
    return;
  }
  emit(record.t, record.x, record.P, record.signals_used, out);
}

void TightEstimator::Impl::emit(double t, const State& x, const StateMatrix& P, int signals,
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
    owner->publish(std::nullopt, out);  // an epoch without fix; the lane belief not stepped
    return;
  }
  if (lane_hmm && !options.smooth) {
    const LaneRecognition lane = recognise_lane(*context.road, e.position);
    const double sigma = std::max(lateral_sigma(*context.road, lane.station_m, e.covariance), 0.05);
    const auto emission =
        tight::lane_emission(*context.road, lane.offset_m, sigma, options.lanes.emission_exponent);
    const auto& belief = lane_hmm->step(last_lane_t ? t - *last_lane_t : 0.0, emission);
    last_lane_t = t;
    const auto best = std::max_element(belief.begin(), belief.end());
    e.lane = static_cast<int>(best - belief.begin());
    e.lane_prob = *best;
  }
  owner->publish(e, out);
}

void TightEstimator::Impl::handle(const io::Event& event) {
  const double t = io::event_time(event);
  if (options.outliers.packet_sigma > 0.0) {
    // The packet screen: the committed filter holds one transmission's readings until the
    // next event (flush_packet).
    const auto* rfid = std::get_if<io::RfidRecord>(&event);
    if (rfid == nullptr || phase != Phase::kCommitted ||
        (!packet.empty() &&
         (packet.front().tag_id != rfid->tag_id || packet.front().t != rfid->t))) {
      flush_packet();
    }
    if (rfid != nullptr && phase == Phase::kCommitted) {
      packet.push_back(*rfid);
      return;
    }
  }
  if (const auto* imu_record = std::get_if<io::ImuRecord>(&event)) {
    on_imu(*imu_record);
  } else if (const auto* rfid = std::get_if<io::RfidRecord>(&event)) {
    on_rfid(*rfid);
    if (lost_lock && phase == Phase::kCommitted) relocalise(t);
    review(t);
  } else if (const auto* wheel_record = std::get_if<io::WheelRecord>(&event)) {
    on_wheel(*wheel_record);
  } else if (const auto* compass_record = std::get_if<io::CompassRecord>(&event)) {
    on_compass(*compass_record);
  } else if (const auto* fix = std::get_if<io::GnssRecord>(&event)) {
    on_gnss(*fix);
  } else if (const auto* odometry_record = std::get_if<io::OdometryRecord>(&event)) {
    on_odometry(*odometry_record);
  } else if (const auto* range = std::get_if<io::RangeRecord>(&event)) {
    on_range(*range);
  }
}

// Before any filter exists: remember the latest sensor values; the first usable reading
// opens the gathering window.
void TightEstimator::Impl::wait(const io::Event& event) {
  const double t = io::event_time(event);
  if (const auto* rfid = std::get_if<io::RfidRecord>(&event)) {
    // The pipeline resolved the tag and the antenna.
    const site::Tag* tag = context.tags->find(rfid->tag_id);
    const double r1 = tag->r1.value_or(law.r1);
    const double implied = law.implied_distance(rfid->rssi, r1);
    if (implied <= options.ranging.max_range_m) {
      phase = Phase::kGathering;
      t_search = t;
      gathered.push_back({false, t, event});
      return;
    }
    static_cast<void>(convert(*rfid));  // accounts for it (beyond ranging.max_range_m)
    return;
  }
  if (const auto* imu_record = std::get_if<io::ImuRecord>(&event)) imu = *imu_record;
  if (const auto* w = std::get_if<io::WheelRecord>(&event)) wheel = w->speed;
  if (const auto* c = std::get_if<io::CompassRecord>(&event)) compass = math::wrap_angle(c->yaw);
  if (const auto* o = std::get_if<io::OdometryRecord>(&event)) {
    if (options.use_odometry) wheel = o->speed_mps;
  }
  ignore(reasons::kBeforeInitialisation);
}

void TightEstimator::Impl::process(const io::Event& event) {
  const double t = io::event_time(event);
  // `initial:` describes the car when the drive starts: a search that restarts later (no
  // hypothesis dominated) looks from its readings, never from that stale state again.
  if (phase == Phase::kWaiting && options.initial.position && !commit_time) {
    start_known(t, options.initial);
  }
  if (phase != Phase::kCommitted && options.use_gnss) {
    if (const auto* fix = std::get_if<io::GnssRecord>(&event)) {
      // A fix beats the search: the readings gathered so far were before initialisation.
      if (phase == Phase::kGathering) {
        drop_gathered(replayed);
        phase = Phase::kWaiting;
      }
      start_from_fix(*fix);  // the fix is the prior: not applied again as a row
      use();
      return;
    }
  }
  switch (phase) {
    case Phase::kWaiting:
      wait(event);
      return;
    case Phase::kGathering:
      gathered.push_back({false, t, event});
      if (t - t_search >= options.start.window_s) replay(replayed);
      return;
    case Phase::kSearching:
    case Phase::kCommitted:
      handle(event);
      return;
  }
}

void TightEstimator::Impl::replay(std::vector<Estimate>& out) {
  std::vector<Gathered> items = std::move(gathered);
  gathered.clear();
  std::vector<io::Event> window;
  for (const Gathered& item : items) {
    if (!item.epoch) window.push_back(item.event);
  }
  const double t_first = items.front().t;  // the reading that opened the window
  if (!start_search(t_first, window)) {
    phase = Phase::kWaiting;
    gathered = std::move(items);
    drop_gathered(out);
    return;
  }
  // Events and epochs in their order: each epoch after the events at or before it.
  for (const Gathered& item : items) {
    if (item.epoch) {
      epoch(item.t, out);
    } else {
      handle(item.event);
    }
  }
}

void TightEstimator::Impl::drop_gathered(std::vector<Estimate>& out) {
  for (const Gathered& item : gathered) {
    if (item.epoch) {
      owner->publish(std::nullopt, out);
    } else {
      wait_accounted(item.event);
    }
  }
  gathered.clear();
}

void TightEstimator::Impl::wait_accounted(const io::Event& event) {
  if (const auto* rfid = std::get_if<io::RfidRecord>(&event)) {
    if (!convert(*rfid)) return;
  }
  ignore(reasons::kBeforeInitialisation);
}

void TightEstimator::Impl::finish(std::vector<Estimate>& out) {
  flush_packet();
  if (phase == Phase::kGathering) replay(out);
  if ((options.smooth || options.smoother_lag_s > 0.0) && !records.empty()) {
    const std::vector<tight::SmoothedEpoch> smoothed = tight::smooth(records);
    const std::size_t first = out.size();
    for (std::size_t k = 0; k < smoothed.size(); ++k) {
      emit(smoothed[k].t, smoothed[k].x, smoothed[k].P, records[k].signals_used, out);
    }
    if (options.smooth && lane_hmm) {
      std::vector<Estimate> estimates(out.begin() + static_cast<std::ptrdiff_t>(first), out.end());
      smooth_lanes(estimates);
      std::copy(estimates.begin(), estimates.end(),
                out.begin() + static_cast<std::ptrdiff_t>(first));
    }
    records.clear();
  }
}

std::string TightEstimator::Impl::not_started_reason() const {
  if (commit_time) return {};
  return restarts > 0 || phase == Phase::kSearching
             ? "the start search found no hypothesis that dominated its rivals (" +
                   std::to_string(restarts + 1) + " searches of up to start.max_wait_s)"
             : "no RFID reading of a known tag within ranging.max_range_m to start from";
}

void TightEstimator::Impl::smooth_lanes(std::vector<Estimate>& estimates) const {
  std::vector<double> times;
  std::vector<std::vector<double>> emissions;
  for (const Estimate& e : estimates) {
    const LaneRecognition lane = recognise_lane(*context.road, e.position);
    const double sigma = std::max(lateral_sigma(*context.road, lane.station_m, e.covariance), 0.05);
    times.push_back(e.t);
    emissions.push_back(
        tight::lane_emission(*context.road, lane.offset_m, sigma, options.lanes.emission_exponent));
  }
  const auto posterior = lane_hmm->smooth(times, emissions);
  for (std::size_t k = 0; k < estimates.size(); ++k) {
    const auto best = std::max_element(posterior[k].begin(), posterior[k].end());
    estimates[k].lane = static_cast<int>(best - posterior[k].begin());
    estimates[k].lane_prob = *best;
  }
}

namespace {

// The pipeline's settings from tight's options (validated first, for tight's messages).
PipelineOptions tight_schedule(const TightOptions& options) {
  options.validate();
  PipelineOptions pipeline;
  pipeline.output_rate_hz = options.output_rate_hz;
  pipeline.reorder_window_s = options.reorder_window_s;  // tight's option, the pipeline's window
  pipeline.max_coast_s = options.max_coast_s;
  pipeline.group_by_time = false;  // every reading at its own time
  return pipeline;
}

}  // namespace

TightEstimator::TightEstimator(const EstimatorContext& context, const TightOptions& options)
    : EventPipeline(context, tight_schedule(options)),
      impl_(std::make_unique<Impl>(this, context, options)),
      options_(options) {}
TightEstimator::~TightEstimator() = default;

void TightEstimator::on_received(const io::Event& event) {
  if (options_.self_calibration.passes > 0) events_.push_back(event);
}

void TightEstimator::on_imu(const io::ImuRecord& imu) { impl_->process(imu); }

void TightEstimator::on_odometry(const io::OdometryRecord& odometry) { impl_->process(odometry); }

void TightEstimator::on_group(const EventGroup& group) {
  // One reading per group (group_by_time false), in the stream's sensor order otherwise.
  if (group.wheel_speed_mps) impl_->process(io::WheelRecord{group.t, *group.wheel_speed_mps});
  if (group.compass_yaw_rad) impl_->process(io::CompassRecord{group.t, *group.compass_yaw_rad});
  if (group.gnss) impl_->process(*group.gnss);
  for (const RadioRangeReading& range : group.ranges) impl_->process(range.record);
  for (const TagReading& reading : group.rfid) impl_->process(reading.record);
}

void TightEstimator::on_epoch(double t, std::vector<Estimate>& out) {
  // Estimates of a replay run from an event hook come first: their epochs are earlier.
  out.insert(out.end(), impl_->replayed.begin(), impl_->replayed.end());
  impl_->replayed.clear();
  impl_->epoch(t, out);
}

void TightEstimator::on_finish(std::vector<Estimate>& out) {
  out.insert(out.end(), impl_->replayed.begin(), impl_->replayed.end());
  impl_->replayed.clear();
  if (options_.self_calibration.passes == 0) {
    impl_->finish(out);
    return;
  }
  std::vector<Estimate> track;
  impl_->finish(track);
  self_calibrate(track);
  out.insert(out.end(), track.begin(), track.end());
}

std::string TightEstimator::not_started_reason() const { return impl_->not_started_reason(); }

const tight::RssiLaw& TightEstimator::law() const { return impl_->law; }
double TightEstimator::rssi_sigma() const { return impl_->options.rssi_sigma; }
const tight::ImageLaw* TightEstimator::image_law() const {
  return impl_->image ? &*impl_->image : nullptr;
}
const tight::TightFilter* TightEstimator::filter() const {
  return impl_->phase == Impl::Phase::kCommitted && !impl_->bank.empty()
             ? &impl_->bank.front().filter
             : nullptr;
}
std::size_t TightEstimator::hypotheses() const {
  return impl_->phase == Impl::Phase::kSearching ? impl_->bank.size() : 0;
}
std::optional<double> TightEstimator::commit_time() const { return impl_->commit_time; }

std::pair<int, int> TightEstimator::re_searches() const {
  return {impl_->relocalisations, impl_->held_commits};
}
long TightEstimator::linearised_rows() const { return impl_->linearised_rows; }

std::unique_ptr<Estimator> make_tight_estimator(const EstimatorContext& context,
                                                const YAML::Node& config) {
  return std::make_unique<TightEstimator>(context, TightOptions::from_yaml(config));
}

}  // namespace tagnav::estimators
