// The `tight` event loop (docs/methods/tight.md): time and value checks, the phases (waiting,
// gathering, searching, committed), epochs, smoothing and lanes, and the public estimator.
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
#include "tagnav/estimators/song_common.hpp"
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

// Epochs further ahead than this are counted without fix in one go (a corrupt timestamp far
// in the future must not make the output loop run for ages).
constexpr long long kMaxEpochsPerEvent = 100000;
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

TightEstimator::Impl::Impl(const EstimatorContext& c, const TightOptions& o)
    : context(c), options(o) {
  options.validate();
  if (context.tags == nullptr) {
    throw Error("tags.csv", 0, "tag_id", "the tight method needs the tag database");
  }
  if (context.meta != nullptr && context.meta->imu.present && context.meta->imu.rate_hz > 0.0) {
    options.process_noise.imu_rate_hz = context.meta->imu.rate_hz;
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
  if (!dbm && (!options.ranging.exponent || (!options.ranging.r1 && !every_tag_has_r1))) {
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

double TightEstimator::Impl::epoch_time(long long k) const {
  return static_cast<double>(k) / options.output_rate_hz;
}

void TightEstimator::Impl::close_epochs(double t, bool inclusive, std::vector<Estimate>& out) {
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
    ++summary.epochs_without_fix;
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
  out.push_back(e);
  ++summary.epochs;
}

void TightEstimator::Impl::handle(const io::Event& event, std::vector<Estimate>& out) {
  const double t = io::event_time(event);
  close_epochs(t, false, out);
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
void TightEstimator::Impl::wait(const io::Event& event, std::vector<Estimate>& out) {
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
  if (const auto* o = std::get_if<io::OdometryRecord>(&event)) {
    if (options.use_odometry) wheel = o->speed_mps;
  }
  ignore("before initialisation");
}

void TightEstimator::Impl::process(const io::Event& event, std::vector<Estimate>& out) {
  const double t = io::event_time(event);
  if (const char* reason = song::input_rejection(event, last_t)) {
    reject(reason);
    return;
  }
  last_t = t;
  if (!next_epoch) next_epoch = static_cast<long long>(std::ceil(t * options.output_rate_hz));
  if (phase == Phase::kWaiting && options.initial.position) start_known(t, options.initial);
  if (phase != Phase::kCommitted && options.use_gnss) {
    if (const auto* fix = std::get_if<io::GnssRecord>(&event)) {
      // A fix beats the search: the readings gathered so far were before initialisation.
      if (phase == Phase::kGathering) {
        for (const io::Event& gathered_event : gathered) wait_accounted(gathered_event);
        gathered.clear();
        phase = Phase::kWaiting;
      }
      close_epochs(t, false, out);  // the epochs before the fix have none
      start_from_fix(*fix);         // the fix is the prior: not applied again as a row
      use();
      return;
    }
  }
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

void TightEstimator::Impl::replay(std::vector<Estimate>& out) {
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

void TightEstimator::Impl::wait_accounted(const io::Event& event) {
  if (const auto* rfid = std::get_if<io::RfidRecord>(&event)) {
    if (!convert(*rfid)) return;
  }
  ignore("before initialisation");
}

void TightEstimator::Impl::finish(std::vector<Estimate>& out) {
  if (phase == Phase::kGathering) replay(out);
  if (last_t) close_epochs(*last_t, true, out);
  if (!commit_time) {
    // RunSummary::not_started_reason: what the start lacked, for `tagnav locate`.
    summary.not_started_reason =
        restarts > 0 || phase == Phase::kSearching
            ? "the start search found no hypothesis that dominated its rivals (" +
                  std::to_string(restarts + 1) + " searches of up to start.max_wait_s)"
            : "no RFID reading of a known tag within ranging.max_range_m to start from";
  }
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

TightEstimator::TightEstimator(const EstimatorContext& context, const TightOptions& options)
    : impl_(std::make_unique<Impl>(context, options)), context_(context), options_(options) {}
TightEstimator::~TightEstimator() = default;

namespace {

// Min-heap order of the reorder buffer: earliest time first; at one time the event stream's
// sensor order (io/event_stream.hpp: imu < odometry < wheel < compass < gnss < range < rfid),
// RFID readings by (tag, antenna), then arrival order — so the released order does not
// depend on how late a reading came.
int sensor_rank(const io::Event& event) {
  // Ranks by variant index: Rfid, Imu, Wheel, Compass, Range, Gnss, Odometry.
  constexpr int kRank[] = {6, 0, 2, 3, 5, 4, 1};
  static_assert(std::variant_size_v<io::Event> == std::size(kRank),
                "a new event kind needs a rank");
  return kRank[event.index()];
}
struct LaterPending {
  template <class P>
  bool operator()(const P& a, const P& b) const {
    if (a.t != b.t) return a.t > b.t;
    const int ra = sensor_rank(a.event);
    const int rb = sensor_rank(b.event);
    if (ra != rb) return ra > rb;
    // Readings of one instant in (tag, antenna) order: an EKF's sequential updates depend
    // on their order, and this one does not depend on which of them came late.
    const auto* fa = std::get_if<io::RfidRecord>(&a.event);
    const auto* fb = std::get_if<io::RfidRecord>(&b.event);
    if (fa != nullptr && fb != nullptr &&
        (fa->tag_id != fb->tag_id || fa->antenna != fb->antenna)) {
      return fa->tag_id != fb->tag_id ? fa->tag_id > fb->tag_id : fa->antenna > fb->antenna;
    }
    return a.arrival > b.arrival;
  }
};

}  // namespace

void TightEstimator::release(const io::Event& event, std::vector<Estimate>& out) {
  if (options_.self_calibration.passes > 0) events_.push_back(event);
  impl_->process(event, out);
}

void TightEstimator::release_until(double t, std::vector<Estimate>& out) {
  while (!pending_.empty() && pending_.front().t <= t) {
    std::pop_heap(pending_.begin(), pending_.end(), LaterPending{});
    const io::Event event = std::move(pending_.back().event);
    pending_.pop_back();
    release(event, out);
  }
}

void TightEstimator::process(const io::Event& event, std::vector<Estimate>& out) {
  const double t = io::event_time(event);
  if (!(options_.reorder_window_s > 0.0) || !std::isfinite(t)) {
    release(event, out);  // a non-finite time is rejected by the run, not buffered
    return;
  }
  // An event older than what was already released is fed at once: the run rejects it as
  // time going backwards (beyond the window, nothing can place it).
  pending_.push_back({t, arrivals_++, event});
  std::push_heap(pending_.begin(), pending_.end(), LaterPending{});
  newest_t_ = arrivals_ == 1 ? t : std::max(newest_t_, t);
  release_until(newest_t_ - options_.reorder_window_s, out);
}

const RunSummary& TightEstimator::summary() const { return impl_->summary; }
const tight::RssiLaw& TightEstimator::law() const { return impl_->law; }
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

std::unique_ptr<Estimator> make_tight_estimator(const EstimatorContext& context,
                                                const YAML::Node& config) {
  return std::make_unique<TightEstimator>(context, TightOptions::from_yaml(config));
}

}  // namespace tagnav::estimators
