// `tight`: starting — from a known `initial:` state, or by the multi-hypothesis search over
// the road (tight_start.hpp lays the grid; here the bank is scored, pruned and committed).
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <variant>

#include "tagnav/estimators/tight_start.hpp"
#include "tagnav/geo/road.hpp"
#include "tagnav/math/angles.hpp"
#include "tagnav/site/tag_database.hpp"
#include "tight_impl.hpp"

namespace tagnav::estimators {
namespace {

using tight::State;
using tight::StateMatrix;

// Speed prior of a GNSS start without speed or wheel: a road vehicle's range [m/s].
constexpr double kUnknownSpeedSigmaMps = 15.0;
// Heading prior of a GNSS start from the road's heading alone [rad].
constexpr double kRoadHeadingSigmaRad = 0.3;
// Offset-bank members closer than this in speed (and a quarter step in position) are the
// same hypothesis: about a tenth of the ~0.5 m/s a 0.5 m offset leaves a filter to make up
// over its first second (tunnel_curved_2km seed 102: a member 0.5 m behind caught up with
// the output at +0.6 m/s) [m/s].
constexpr double kBankMergeSpeedMps = 0.05;

// (x, P) with the wheel scale moved to `scale` ± `sigma`, independent of the rest, and the speed
// moved with it so that what the wheel reads, w = (1 + s) v (tight_model.cpp wheel row), still
// fits: v = w / (1 + scale), ∂v/∂s = −v / (1 + scale), var(v) = (∂v/∂s)² σ² + the speed's
// variance beyond its scale share, Cov(v, s) = ∂v/∂s σ². The reopened scale at the commit
// (scale 0) and the scale banks lay their hypotheses with it.
void lay_at_wheel_scale(State& x, StateMatrix& P, double scale, double sigma) {
  const double w = (1.0 + x(tight::kWheelScale)) * x(tight::kSpeed);
  const double own =
      std::max(P(tight::kSpeed, tight::kSpeed) -
                   x(tight::kSpeed) * x(tight::kSpeed) * P(tight::kWheelScale, tight::kWheelScale),
               0.0);
  x(tight::kWheelScale) = scale;
  x(tight::kSpeed) = w / (1.0 + scale);
  const double dv_ds = -x(tight::kSpeed) / (1.0 + scale);
  for (int i : {tight::kWheelScale, tight::kSpeed}) {
    P.row(i).setZero();
    P.col(i).setZero();
  }
  P(tight::kWheelScale, tight::kWheelScale) = sigma * sigma;
  P(tight::kSpeed, tight::kSpeed) = dv_ds * dv_ds * sigma * sigma + own;
  P(tight::kSpeed, tight::kWheelScale) = P(tight::kWheelScale, tight::kSpeed) =
      dv_ds * sigma * sigma;
}

}  // namespace

StateMatrix TightEstimator::Impl::bias_covariance() const {
  StateMatrix P = StateMatrix::Zero();
  const auto& b = options.biases;
  P(tight::kGyroBias, tight::kGyroBias) = b.gyro_bias_sigma_radps * b.gyro_bias_sigma_radps;
  P(tight::kAccelBias, tight::kAccelBias) = b.accel_bias_sigma_mps2 * b.accel_bias_sigma_mps2;
  P(tight::kWheelScale, tight::kWheelScale) = b.wheel_scale_sigma * b.wheel_scale_sigma;
  P(tight::kCompassBias, tight::kCompassBias) = b.compass_bias_sigma_rad * b.compass_bias_sigma_rad;
  return P;
}

void TightEstimator::Impl::start_from_fix(const io::GnssRecord& fix) {
  TightOptions::Initial init = options.initial;
  init.position = fix.position.head<2>();
  init.sigma_position_m = fix.sigma_h_m > 0.0 ? fix.sigma_h_m : options.gnss_sigma_m;
  if (fix.course_rad) init.yaw = *fix.course_rad;
  // Speed: the fix's, else the wheel's, else unknown (a wide prior).
  if (fix.speed_mps) {
    init.speed_mps = *fix.speed_mps;
  } else if (wheel && options.use_wheel) {
    init.speed_mps = *wheel;
  } else {
    init.speed_mps = 0.0;
    init.sigma_speed_mps = std::max(init.sigma_speed_mps, kUnknownSpeedSigmaMps);
  }
  // Heading without course or compass: the road's (either direction is then a guess).
  if (!init.yaw && !(compass && options.use_compass)) {
    init.sigma_yaw_rad = std::max(init.sigma_yaw_rad, kRoadHeadingSigmaRad);
  }
  start_known(fix.t, init);
}

void TightEstimator::Impl::start_known(double t, const TightOptions::Initial& init) {
  State x = State::Zero();
  x.head<2>() = *init.position;
  double yaw = 0.0;
  if (init.yaw) {
    yaw = *init.yaw;
  } else if (compass) {
    yaw = *compass;
  } else if (context.road != nullptr) {
    yaw =
        context.road->heading_at(context.road->project(Eigen::Vector3d(x(0), x(1), 0.0)).station_m);
  }
  x(tight::kYaw) = math::wrap_angle(yaw);
  x(tight::kSpeed) = init.speed_mps;
  StateMatrix P = bias_covariance();
  P(tight::kPe, tight::kPe) = P(tight::kPn, tight::kPn) =
      init.sigma_position_m * init.sigma_position_m;
  P(tight::kSpeed, tight::kSpeed) = init.sigma_speed_mps * init.sigma_speed_mps;
  P(tight::kYaw, tight::kYaw) = init.sigma_yaw_rad * init.sigma_yaw_rad;
  bank.clear();
  bank.push_back({make_filter(x, P), {}, 0});
  t_filter = t;
  phase = Phase::kCommitted;
  commit_time = t;
}

// Lays the hypotheses at time t_first from the gathered readings.
bool TightEstimator::Impl::start_search(double t_first, const std::vector<io::Event>& window) {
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
  // With start.scale_step, each hypothesis also at wheel scale ±step (its speed moved with
  // it, so the wheel row still fits): the scale is then searched, not left to one filter.
  const double step = options.start.scale_step;
  const int scales = step > 0.0 && priors.wheel_speed_mps ? 1 : 0;
  for (const auto& hypothesis : laid) {
    for (int k = -scales; k <= scales; ++k) {
      StateMatrix P = P_bias;
      P.topLeftCorner<4, 4>() = hypothesis.P;
      State x = State::Zero();
      x.head<4>() = hypothesis.x;
      if (scales > 0) {
        x(tight::kWheelScale) = k * step;
        x(tight::kSpeed) = hypothesis.x(2) / (1.0 + k * step);
        P(tight::kWheelScale, tight::kWheelScale) = 0.25 * step * step;  // half a step, 1σ
      }
      bank.push_back({make_filter(x, P), {}, static_cast<int>(bank.size())});
    }
  }
  t_filter = t_first;
  t_search = t_first;
  phase = Phase::kSearching;
  start_searching = true;
  confirming.reset();
  searched_m = 0.0;
  searched_t = t_first;
  return true;
}

// TightOptions::Start::reopen_heading_sigma_rad: as the scale below, the search's winner has a
// heading and gyro bias fitted to its window and selected from thousands of rivals, so their
// σ is optimistic; the committed filter's rows observe them afresh.
void TightEstimator::Impl::reopen_heading(Hypothesis& h) const {
  const double sigma = options.start.reopen_heading_sigma_rad;
  if (sigma <= 0.0) return;
  State x = h.filter.state();
  StateMatrix P = h.filter.covariance();
  for (const int k : {tight::kYaw, tight::kGyroBias}) {
    P.row(k).setZero();
    P.col(k).setZero();
  }
  P(tight::kYaw, tight::kYaw) = sigma * sigma;  // the heading's mean kept
  const double bias_sigma = options.biases.gyro_bias_sigma_radps;
  P(tight::kGyroBias, tight::kGyroBias) = bias_sigma * bias_sigma;
  x(tight::kGyroBias) = 0.0;
  h.filter = make_filter(x, P);
}

void TightEstimator::Impl::reopen_scale(Hypothesis& h) const {
  const double sigma = options.start.reopen_scale_sigma;
  if (sigma <= 0.0 || !wheel || !options.use_wheel) return;
  State x = h.filter.state();
  StateMatrix P = h.filter.covariance();
  // The scale back at 0 ± σ, independent of the rest, and the speed the wheel's (v = w): var(v)
  // = w² σ² + the speed's variance beyond its scale share, Cov(v, s) = −w σ². A fresh filter:
  // the winner's log-likelihood is no longer needed, and shared errors (`correlated`) open
  // afresh.
  lay_at_wheel_scale(x, P, 0.0, sigma);
  h.filter = make_filter(x, P);
}

// TightOptions::Start::confirm_tags: the leader's margin, reached on the readings so far, is
// confirmed when the same hypothesis still leads after readings of confirm_tags further
// distinct tags (a new leader, or a lapse of the margin, starts the count again: review).
bool TightEstimator::Impl::confirmed() {
  const int leader = bank.front().id;
  if (!confirming || *confirming != leader) {
    confirming = leader;
    confirm_tag = last_tag;
    confirm_tags_seen.clear();
    return false;
  }
  if (last_tag && last_tag != confirm_tag &&
      std::find(confirm_tags_seen.begin(), confirm_tags_seen.end(), *last_tag) ==
          confirm_tags_seen.end()) {
    confirm_tags_seen.push_back(*last_tag);
  }
  return static_cast<int>(confirm_tags_seen.size()) >= options.start.confirm_tags;
}

void TightEstimator::Impl::open_scale_bank() {
  const double step = options.start.scale_bank_step;
  if (step <= 0.0 || !wheel || !options.use_wheel) return;
  const State x0 = bank.front().filter.state();
  const StateMatrix P0 = bank.front().filter.covariance();
  // As reopen_scale: each member has its own scale s_k with σ = step / 2, independent of the
  // rest, and the speed that keeps the wheel's reading.
  const double sigma = 0.5 * step;
  std::vector<Hypothesis> members;
  for (const double s : {0.0, step, -step}) {
    State x = x0;
    StateMatrix P = P0;
    lay_at_wheel_scale(x, P, s, sigma);
    members.push_back({make_filter(x, P), bank.front().road, static_cast<int>(members.size())});
  }
  bank = std::move(members);
}

void TightEstimator::Impl::review_scale_bank() {
  const double step = options.start.scale_bank_step;
  // A member that converged onto a better one (scale within half a step, position within a
  // quarter of the rivals' separation) is the same hypothesis: drop the worse.
  for (std::size_t i = 0; i < bank.size(); ++i) {
    for (std::size_t j = i + 1; j < bank.size(); ++j) {
      const State& a = bank[i].filter.state();
      const State& b = bank[j].filter.state();
      if (std::abs(a(tight::kWheelScale) - b(tight::kWheelScale)) < 0.5 * step &&
          (a.head<2>() - b.head<2>()).norm() < 0.25 * options.start.separation_m) {
        const std::size_t worse =
            bank[i].filter.log_likelihood() < bank[j].filter.log_likelihood() ? i : j;
        bank.erase(bank.begin() + static_cast<std::ptrdiff_t>(worse));
        return;  // one change per row: the indices moved
      }
    }
  }
  if (bank.size() < 2) return;
  std::size_t best = 0;
  for (std::size_t i = 1; i < bank.size(); ++i) {
    if (bank[i].filter.log_likelihood() > bank[best].filter.log_likelihood()) best = i;
  }
  double rival = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < bank.size(); ++i) {
    if (i != best) rival = std::max(rival, bank[i].filter.log_likelihood());
  }
  if (bank[best].filter.log_likelihood() - rival >= options.start.commit_log_ratio) {
    Hypothesis kept = std::move(bank[best]);
    bank.clear();
    bank.push_back(std::move(kept));
  }
}

void TightEstimator::Impl::open_offset_bank() {
  const double step = options.start.offset_bank_m;
  const geo::Road* road = context.road;
  // With a wheel only: the fault the bank answers is a commit off the track that a wrong
  // speed explains (docs/methods/tight.md "Session 11, part 2"); without a wheel (Togashi's
  // road) the bank was worse on the tuning seeds, noise-free drive included.
  if (step <= 0.0 || road == nullptr || bank.empty() || !wheel || !options.use_wheel) return;
  const State x0 = bank.front().filter.state();
  const StateMatrix P0 = bank.front().filter.covariance();
  const geo::RoadCoordinates rc = road->project(Eigen::Vector3d(x0(0), x0(1), 0.0));
  // Member 0 is the winner itself; the others are moved along the road (its curvature
  // followed) at the same lateral offset, the covariance kept: the search's σ is about the
  // cell's, and the offsets are the alternatives it cannot tell apart from its window.
  std::vector<Hypothesis> members;
  members.push_back(std::move(bank.front()));
  const int count = options.start.offset_bank_count;
  const double across = options.start.offset_bank_lateral_m;
  const int lateral = across > 0.0 ? 1 : 0;
  const double half = std::max(0.5 * road->width_m() - options.road_constraint.margin_m, 0.0);
  for (int j = -lateral; j <= lateral; ++j) {
    const double offset = rc.offset_m + j * across;
    if (j != 0 && std::abs(offset) > half + 1e-9) continue;  // off the road
    for (int k = -count; k <= count; ++k) {
      if (k == 0 && j == 0) continue;  // the winner itself
      const Eigen::Vector3d p = road->point_at(rc.station_m + k * step, offset);
      State x = x0;
      x(tight::kPe) = p.x();
      x(tight::kPn) = p.y();
      members.push_back({make_filter(x, P0), {}, static_cast<int>(members.size())});
    }
  }
  const double scale_step = options.start.offset_bank_scale_step;
  if (scale_step > 0.0) {
    // As open_scale_bank: w = (1 + s) v is what the wheel reads; each copy at s ± step with
    // σ_s = step / 2, independent of the rest, and v = w / (1 + s).
    const std::size_t positions = members.size();
    for (std::size_t m = 0; m < positions; ++m) {
      const State xm = members[m].filter.state();
      const StateMatrix Pm = members[m].filter.covariance();
      const double sigma = 0.5 * scale_step;
      for (const double ds : {scale_step, -scale_step}) {
        State x = xm;
        StateMatrix P = Pm;
        lay_at_wheel_scale(x, P, xm(tight::kWheelScale) + ds, sigma);
        members.push_back({make_filter(x, P), {}, static_cast<int>(members.size())});
      }
    }
  }
  bank = std::move(members);
}

void TightEstimator::Impl::review_offset_bank() {
  // The output (the front) stays until a member leads it by commit_log_ratio: the leader of
  // a few rows is a chance (following it moved the first output 1 m on a right commit, and
  // measured worse on the benchmark's tuning seeds); the leader then takes the front.
  std::size_t best = 0;
  for (std::size_t i = 1; i < bank.size(); ++i) {
    if (bank[i].filter.log_likelihood() > bank[best].filter.log_likelihood()) best = i;
  }
  const double lead = bank[best].filter.log_likelihood();
  if (bank.front().filter.log_likelihood() <= lead - options.start.commit_log_ratio) {
    std::swap(bank[0], bank[best]);
  }
  const double merge_m =
      0.25 * (options.start.offset_bank_lateral_m > 0.0
                  ? std::min(options.start.offset_bank_m, options.start.offset_bank_lateral_m)
                  : options.start.offset_bank_m);
  // Members commit_log_ratio behind the leader are dropped, and so is one that converged
  // onto a better member (the bank is short: a quadratic pass costs nothing).
  std::size_t kept = 1;  // the front, kept (it is within commit_log_ratio or the leader)
  for (std::size_t i = 1; i < bank.size(); ++i) {
    if (bank[i].filter.log_likelihood() <= lead - options.start.commit_log_ratio) continue;
    const State& a = bank[i].filter.state();
    bool merged = false;
    for (std::size_t j = 0; j < kept && !merged; ++j) {
      const State& b = bank[j].filter.state();
      if ((a.head<2>() - b.head<2>()).norm() >= merge_m ||
          std::abs(a(tight::kSpeed) - b(tight::kSpeed)) >= kBankMergeSpeedMps) {
        continue;
      }
      // The same hypothesis: one copy stays. Onto the output, the output (a member that
      // caught up with it has done so at a wrong speed: the output changes only by the
      // lead above); else the better, in the earlier slot.
      merged = true;
      if (j != 0 && bank[i].filter.log_likelihood() > bank[j].filter.log_likelihood()) {
        bank[j] = std::move(bank[i]);
      }
    }
    if (merged) continue;
    if (kept != i) bank[kept] = std::move(bank[i]);
    ++kept;
  }
  bank.erase(bank.begin() + static_cast<std::ptrdiff_t>(kept), bank.end());
}

// With start.scale_step, hypotheses half a step apart in wheel scale are kept apart (not
// merged, rivals of the leader, outside its basin) until the readings separate them.
bool TightEstimator::Impl::same_scale_class(const State& a, const State& b) const {
  const double step = options.start.scale_step;
  return step <= 0.0 || std::abs(a(tight::kWheelScale) - b(tight::kWheelScale)) < 0.5 * step;
}

std::optional<std::pair<tight::State, tight::StateMatrix>> TightEstimator::Impl::dominant_basin()
    const {
  const double radius = options.start.basin_m;
  if (radius <= 0.0 || bank.empty()) return std::nullopt;
  const State& leader = bank.front().filter.state();
  const double best = bank.front().filter.log_likelihood();
  // Weights e^(ℓ_i − ℓ_best): the hypotheses laid with equal prior weight, each a Gaussian of
  // the bank's mixture posterior. The basin's members are moment-matched about the leader
  // (yaw differences wrapped, so the mean is near ψ_leader, not across ±π).
  auto in_basin = [&](const State& x) {
    return (x.head<2>() - leader.head<2>()).norm() <= radius &&
           std::abs(math::angle_difference(x(tight::kYaw), leader(tight::kYaw))) <= 0.5 &&
           same_scale_class(x, leader);
  };
  auto from_leader = [&](const State& x) {
    State d = x - leader;
    d(tight::kYaw) = math::angle_difference(x(tight::kYaw), leader(tight::kYaw));
    return d;
  };
  double inside = 0.0, outside = 0.0;
  State mean = State::Zero();
  for (const Hypothesis& h : bank) {
    const double w = std::exp(h.filter.log_likelihood() - best);
    if (!in_basin(h.filter.state())) {
      outside += w;
      continue;
    }
    inside += w;
    mean += w * from_leader(h.filter.state());
  }
  if (!(outside <= inside * std::exp(-options.start.commit_log_ratio))) return std::nullopt;
  mean /= inside;
  StateMatrix covariance = StateMatrix::Zero();
  for (const Hypothesis& h : bank) {
    if (!in_basin(h.filter.state())) continue;
    const State d = from_leader(h.filter.state()) - mean;
    const double w = std::exp(h.filter.log_likelihood() - best) / inside;
    covariance += w * (h.filter.covariance() + d * d.transpose());
  }
  // Compact: the basin's edge at least 3σ from its mean on the widest horizontal axis.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> spread(covariance.topLeftCorner<2, 2>(),
                                                              Eigen::EigenvaluesOnly);
  if (!(spread.eigenvalues().maxCoeff() <= radius * radius / 9.0)) return std::nullopt;
  State x = leader + mean;
  x(tight::kYaw) = math::wrap_angle(x(tight::kYaw));
  covariance = 0.5 * (covariance + covariance.transpose());
  return std::pair{x, covariance};
}

// Prunes the bank and commits when one hypothesis dominates its best distinct rival (or,
// with start.basin_m, one basin dominates the bank: its moments are committed).
void TightEstimator::Impl::review(double t) {
  if (phase != Phase::kSearching || bank.empty()) return;
  std::sort(bank.begin(), bank.end(), [](const Hypothesis& a, const Hypothesis& b) {
    return a.filter.log_likelihood() > b.filter.log_likelihood();
  });
  const double best = bank.front().filter.log_likelihood();
  // Drop the hopeless and the duplicates (a worse hypothesis that converged onto a better),
  // compacting the bank in place: this runs after every reading of a search, and a new
  // vector of ~2 kB hypotheses per call (fresh pages, copies) was ~8 % of a slow start.
  std::size_t kept = 0;
  for (std::size_t i = 0; i < bank.size(); ++i) {
    if (bank[i].filter.log_likelihood() < best - options.start.prune_log_ratio) break;
    const State& a = bank[i].filter.state();
    bool duplicate = false;
    for (std::size_t j = 0; j < kept; ++j) {
      const State& b = bank[j].filter.state();
      if ((a.head<2>() - b.head<2>()).norm() < 0.25 * options.start.separation_m &&
          std::abs(math::angle_difference(a(tight::kYaw), b(tight::kYaw))) < 0.1 &&
          std::abs(a(tight::kSpeed) - b(tight::kSpeed)) < 0.5 && same_scale_class(a, b)) {
        duplicate = true;
        break;
      }
    }
    if (duplicate) continue;
    if (kept != i) bank[kept] = std::move(bank[i]);
    ++kept;
  }
  bank.erase(bank.begin() + static_cast<std::ptrdiff_t>(kept), bank.end());
  if (t - t_search < options.start.min_time_s) return;
  double rival = -std::numeric_limits<double>::infinity();
  const State& leader = bank.front().filter.state();
  for (std::size_t i = 1; i < bank.size(); ++i) {
    const State& other = bank[i].filter.state();
    const bool distinct =
        (other.head<2>() - leader.head<2>()).norm() >= options.start.separation_m ||
        std::abs(math::angle_difference(other(tight::kYaw), leader(tight::kYaw))) > 0.5 ||
        !same_scale_class(other, leader);
    if (distinct) {
      rival = bank[i].filter.log_likelihood();
      break;
    }
  }
  searched_m +=
      std::abs(bank.front().filter.state()(tight::kSpeed)) * std::max(t - searched_t, 0.0);
  searched_t = t;
  // Start::extend_lead: a lead short of the margin but growing is not thrown away at
  // max_wait_s; the extension ends when the lead falls below it or after extend_s.
  const bool extended = options.start.extend_lead > 0.0 &&
                        best - rival >= options.start.extend_lead &&
                        t - t_search <= options.start.max_wait_s + options.start.extend_s;
  const bool restart_due = !extended && t - t_search > options.start.max_wait_s &&
                           searched_m >= options.start.max_wait_m;
  const bool leads = best - rival >= options.start.commit_log_ratio;
  // start.basin_m: before a restart throws the search's evidence away, the moments of a
  // dominant basin are committed instead (a last resort: a search whose leader leads commits
  // as it did, so dense layouts are untouched).
  std::optional<std::pair<State, StateMatrix>> basin;
  if (!leads && restart_due) basin = dominant_basin();
  if (!leads) confirming.reset();  // a lapse: the count starts again at the next lead
  const bool confirm = start_searching && options.start.confirm_tags > 0;
  if ((leads && (!confirm || confirmed())) || basin) {
    if (held_id && options.lock.held_until_beaten && !basin) {
      // The held filter stays unless the winner leads it by the commit margin (a basin's
      // moments, committed when no winner leads, are left as they are).
      const auto held = std::find_if(bank.begin(), bank.end(),
                                     [&](const Hypothesis& h) { return h.id == *held_id; });
      if (held != bank.end() &&
          held->filter.log_likelihood() > best - options.start.commit_log_ratio) {
        std::iter_swap(bank.begin(), held);
      }
    }
    // The held filter committed: the lock was not lost, and its wheel scale is its own.
    const bool kept_held = held_id && bank.front().id == *held_id;
    if (kept_held) ++held_commits;
    if (kept_held && options.lock.learn_outlier_share && trip_burst.second > 0.0) {
      // A false alarm: its burst was the channel's outliers.
      const double share = trip_burst.first / trip_burst.second;
      ++false_alarms;
      outlier_share =
          outlier_share ? *outlier_share + (share - *outlier_share) / false_alarms : share;
    }
    trip_burst = {0.0, 0.0};
    held_id.reset();
    bank.erase(bank.begin() + 1, bank.end());
    if (basin) bank.front().filter = make_filter(basin->first, basin->second);
    const bool first = relocalisations == 0 && !commit_time;  // the start's, not a re-search's
    if (first || (options.start.reopen_every_commit && !kept_held)) {
      reopen_heading(bank.front());
      reopen_scale(bank.front());
    }
    if (first) {
      open_scale_bank();
      open_offset_bank();
    }
    phase = Phase::kCommitted;
    commit_time = t;
    if (options.start.committed_q_yaw_rad2ps > 0.0) {
      // Start::committed_q_yaw_rad2ps: the heading's model error from the commit on.
      tight::ProcessNoise committed = options.process_noise;
      committed.q_yaw_rad2ps = options.start.committed_q_yaw_rad2ps;
      for (Hypothesis& h : bank) h.filter.set_process_noise(committed);
    }
    return;
  }
  if (restart_due) {
    // No hypothesis dominates: begin again from the readings to come (never a wild fix).
    held_id.reset();
    bank.clear();
    phase = Phase::kWaiting;
    ++restarts;
  }
}

void TightEstimator::Impl::relocalise(double t) {
  lost_lock = false;
  gated_times.clear();
  row_times.clear();
  const geo::Road* road = context.road;
  if (road == nullptr || bank.empty()) return;
  const TightOptions::Lock& lock = options.lock;
  const State x0 = bank.front().filter.state();
  const StateMatrix P0 = bank.front().filter.covariance();
  const geo::RoadCoordinates rc = road->project(Eigen::Vector3d(x0(0), x0(1), 0.0));
  const double half = std::max(0.5 * road->width_m() - options.road_constraint.margin_m, 0.0);
  const int lateral = static_cast<int>(std::ceil(2.0 * half / lock.lateral_step_m));
  const double lateral_step = lateral > 0 ? 2.0 * half / lateral : 0.0;
  const int stations = static_cast<int>(std::floor(lock.search_m / lock.station_step_m));
  // Each hypothesis' position σ: its cell's uniform σ (step / √12) × 1.5, as at the start.
  const double sigma_station = 1.5 * lock.station_step_m / std::sqrt(12.0);
  const double sigma_lateral = 1.5 * std::max(lateral_step, lock.station_step_m) / std::sqrt(12.0);
  const Eigen::Vector3d tangent = road->tangent_at(rc.station_m);
  const Eigen::Vector2d along = Eigen::Vector2d(tangent.x(), tangent.y()).normalized();
  const Eigen::Vector2d across(-along.y(), along.x());
  const Eigen::Matrix2d P_position = sigma_station * sigma_station * along * along.transpose() +
                                     sigma_lateral * sigma_lateral * across * across.transpose();
  std::vector<Hypothesis> laid;
  for (int i = -stations; i <= stations; ++i) {
    for (int j = 0; j <= lateral; ++j) {
      const double offset = -half + j * lateral_step;
      const Eigen::Vector3d p = road->point_at(rc.station_m + i * lock.station_step_m, offset);
      State x = x0;
      x(tight::kPe) = p.x();
      x(tight::kPn) = p.y();
      StateMatrix P = P0;  // speed, heading and sensor errors as the lost filter had them
      P.middleRows<2>(tight::kPe).setZero();
      P.middleCols<2>(tight::kPe).setZero();
      P.block<2, 2>(tight::kPe, tight::kPe) = P_position;
      laid.push_back({make_filter(x, P), {}, static_cast<int>(laid.size())});
    }
  }
  held_id.reset();
  if (lock.keep_held) {
    held_id = static_cast<int>(laid.size());
    laid.push_back({make_filter(x0, P0), bank.front().road, *held_id});
  }
  bank = std::move(laid);
  phase = Phase::kSearching;
  start_searching = false;
  confirming.reset();
  searched_m = 0.0;
  searched_t = t;
  t_search = t;
  ++relocalisations;
}

}  // namespace tagnav::estimators
