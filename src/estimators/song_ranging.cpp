#include "tagnav/estimators/song_ranging.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "tagnav/core/error.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/ranging/ranging_model.hpp"
#include "tagnav/site/tag_database.hpp"

namespace tagnav::estimators::song {
namespace {

// T Table V: about -70 dBm at 1 m, the log-distance default on dBm datasets.
constexpr double kDefaultR1Dbm = -70.0;

void require(bool ok, const char* field, const std::string& expected) {
  if (!ok) throw Error("", 0, field, expected);
}
bool positive_finite(double value) { return value > 0.0 && std::isfinite(value); }
bool non_negative_finite(double value) { return value >= 0.0 && std::isfinite(value); }

}  // namespace

void RangingOptions::validate() const {
  require(!r1 || std::isfinite(*r1), "ranging.r1", "expected a finite RSSI at 1 m");
  require(positive_finite(exponent), "ranging.exponent", "expected a path-loss exponent > 0");
  require(positive_finite(range_sigma_m), "ranging.range_sigma_m", "expected > 0 [m]");
  require(non_negative_finite(min_range_m), "ranging.min_range_m", "expected >= 0 [m]");
  require(positive_finite(max_range_m) && max_range_m > min_range_m, "ranging.max_range_m",
          "expected > min_range_m [m]");
  require(positive_finite(radio_sigma_m), "ranging.radio_sigma_m", "expected > 0 [m]");
  require(positive_finite(radio_max_range_m), "ranging.radio_max_range_m", "expected > 0 [m]");
}

RangeConverter::RangeConverter(const EstimatorContext& context, const RangingOptions& options)
    : context_(context), options_(options), default_r1_(options.r1.value_or(kDefaultR1Dbm)) {}

void RangeConverter::require_rssi_conversion(bool only_for_start) const {
  const bool dbm = context_.meta == nullptr || context_.meta->rssi_unit == io::RssiUnit::kDbm;
  if (context_.ranging != nullptr || options_.r1 || dbm || context_.tags == nullptr) return;
  const auto& tags = context_.tags->tags();
  if (tags.empty()) return;  // no tag map: no reading can be converted, none needs a law
  const bool every_tag_has_r1 =
      !tags.empty() && std::all_of(tags.begin(), tags.end(),
                                   [](const site::Tag& tag) { return tag.r1.has_value(); });
  // Without this the default -70 dBm at 1 m turns every 0-255 reading into a range out of
  // limits and the filter silently never initialises.
  if (!every_tag_has_r1) {
    throw Error(
        "dataset.yaml", 0, "rssi_unit",
        "RSSI is not in dBm, so the log-distance default (r1 = -70 dBm at 1 m) does "
        "not apply: give a ranging model (--ranging MODEL.txt, see tagnav calibrate) "
        "or ranging: {r1: ..., exponent: ...} in --config" +
            std::string(only_for_start ? "; or, since this method ranges only for its first "
                                         "fix, initial: {position: [x, y]} in --config"
                                       : ""));
  }
}

std::optional<RangeObservation> RangeConverter::from_rssi(const TagReading& reading,
                                                          const char*& rejection) const {
  RangeObservation range;
  range.tag_id = reading.record.tag_id;
  range.p_tag_enu = reading.tag->position_enu;
  range.p_antenna_body = reading.p_antenna_body;
  double sigma = options_.range_sigma_m;
  const double rssi = reading.record.rssi;
  if (context_.ranging != nullptr) {
    range.range_m = context_.ranging->distance(rssi);
    if (options_.sigma_from_model) sigma = context_.ranging->sigma_distance(rssi);
  } else {
    const double r1 = reading.tag->r1.value_or(default_r1_);
    range.range_m = std::pow(10.0, (r1 - rssi) / (10.0 * options_.exponent));
  }
  if (!std::isfinite(range.range_m) || range.range_m < options_.min_range_m ||
      range.range_m > options_.max_range_m) {
    rejection = reasons::kRangeOutOfLimits;
    return std::nullopt;
  }
  range.sigma_m = positive_finite(sigma) ? sigma : options_.range_sigma_m;
  return range;
}

std::optional<RangeObservation> RangeConverter::from_radio(const RadioRangeReading& reading,
                                                           const char*& rejection) const {
  const io::RangeRecord& record = reading.record;
  if (!(record.range_m >= 0.0) || record.range_m > options_.radio_max_range_m ||
      !(record.sigma_m >= 0.0)) {
    rejection = reasons::kRangeOutOfLimits;
    return std::nullopt;
  }
  RangeObservation range;
  range.tag_id = record.tag_id;
  range.p_tag_enu = reading.tag->position_enu;
  range.p_antenna_body = reading.p_antenna_body;
  range.range_m = record.range_m;
  range.sigma_m = record.sigma_m > 0.0 ? record.sigma_m : options_.radio_sigma_m;
  return range;
}

}  // namespace tagnav::estimators::song
