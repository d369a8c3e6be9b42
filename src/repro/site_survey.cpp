#include "tagnav/repro/site_survey.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "tagnav/core/error.hpp"
#include "tagnav/sim/calibration.hpp"
#include "tagnav/sim/simulate.hpp"

namespace tagnav::repro {
namespace {

/// Default survey reach: the channel's hard range, capped at the Song methods' default range
/// limit (ranges beyond it are rejected by those filters anyway).
constexpr double kDefaultMaxSurveyDistanceM = 30.0;

double mean_antenna_height(const sim::Scenario& scenario) {
  if (scenario.vehicle.antennas.empty()) return scenario.vehicle.height_m;
  double sum = 0.0;
  for (const auto& antenna : scenario.vehicle.antennas) sum += antenna.z();
  return sum / static_cast<double>(scenario.vehicle.antennas.size());
}

double first_tag_height(const sim::Scenario& scenario) {
  if (scenario.tags.empty()) return 0.0;
  const auto& layout = scenario.tags.front();
  switch (layout.kind) {
    case sim::TagLayoutScenario::Kind::kBoundaries:
      return layout.boundaries.height_m;
    case sim::TagLayoutScenario::Kind::kWalls:
      return layout.walls.mounting_height_m;
    case sim::TagLayoutScenario::Kind::kClustered:
      return layout.clustered.mounting_height_m;
    case sim::TagLayoutScenario::Kind::kExplicit:
      return layout.explicit_tags.empty() ? 0.0 : layout.explicit_tags.front().position_enu.z();
  }
  return 0.0;
}

// tight's law from the survey's raw readings. The stand geometry is S §6.1's: reader and tag
// on the site's axis (offset 0), `d` apart along it, at their mounting heights; the image
// law's carrier is the reader's (the scenario's channel), its cross-section the road's.
estimators::tight::SurveyLaw fit_tight_law(const sim::Scenario& scenario,
                                           const sim::CalibrationData& data, double reach,
                                           double reader_height_m, double tag_height_m) {
  namespace tight = estimators::tight;
  const double dz = reader_height_m - tag_height_m;
  std::vector<tight::CalibrationPair> pairs;
  for (const auto& reading : data.raw) {
    if (reading.distance_m > reach + 1e-9) continue;
    tight::CalibrationPair q;
    q.rssi = reading.rssi;
    q.distance_m = std::sqrt(reading.distance_m * reading.distance_m + dz * dz);
    q.link = {0.0, tag_height_m, 0.0, reader_height_m};
    pairs.push_back(q);
  }
  tight::SurveyLawOptions options;
  const geo::RoadSpec road = sim::scenario_road_spec(scenario);
  if (road.width_m() > 0.0 && road.height_m > 0.0) {  // a tunnel: walls and a ceiling
    tight::ImageLaw image;
    image.width_m = road.width_m();
    image.height_m = road.height_m;
    image.frequency_hz = scenario.channel.image.frequency_hz;
    if (scenario.channel.unit == io::RssiUnit::kNormalised255) {
      // the 0-255 scale is a linear map of dBm (docs/simulator.md)
      image.units_per_db =
          255.0 / (scenario.channel.normalised_dbm_at_255 - scenario.channel.normalised_dbm_at_0);
    }
    options.image = image;
  }
  return tight::fit_survey_law(pairs, options);
}

}  // namespace

void SiteSurveyOptions::validate() const {
  if (!(step_m > 0.0) || step_m > 10.0)
    throw Error("", 0, "step_m", "expected a survey step in (0, 10] m");
  if (max_distance_m != 0.0 && (!(max_distance_m > step_m) || max_distance_m > 1000.0))
    throw Error("", 0, "max_distance_m", "expected 0 (automatic) or a distance in (step, 1000] m");
  if (tags < 1) throw Error("", 0, "tags", "expected at least one tag per location");
  if (!(duration_s > 0.0)) throw Error("", 0, "duration_s", "expected a duration > 0 s");
  if (!(max_loo_error_m >= 0.0))
    throw Error("", 0, "max_loo_error_m", "expected 0 (no reach selection) or an error > 0 m");
}

SiteSurvey survey_site(const sim::Scenario& scenario, std::uint64_t seed,
                       const SiteSurveyOptions& options) {
  options.validate();
  const double reach = options.max_distance_m > 0.0
                           ? options.max_distance_m
                           : std::min(scenario.channel.max_range_m, kDefaultMaxSurveyDistanceM);

  SiteSurvey survey;
  survey.reader_height_m = mean_antenna_height(scenario);
  survey.tag_height_m = first_tag_height(scenario);

  sim::CalibrationOptions protocol;
  protocol.tags = options.tags;
  protocol.duration_s = options.duration_s;
  protocol.rate_hz = 1.0;
  protocol.reader_height_m = survey.reader_height_m;
  protocol.tag_height_m = survey.tag_height_m;
  protocol.seed = seed;
  // Integer steps, so that the series is exact multiples of step_m (no accumulated rounding).
  const auto locations = static_cast<int>(std::floor(reach / options.step_m + 1e-9));
  for (int i = 1; i <= locations; ++i) protocol.distances.push_back(options.step_m * i);

  const sim::CalibrationData data = sim::generate_calibration_samples(protocol, scenario.channel);
  char source[160];
  std::snprintf(source, sizeof source,
                "simulated site survey of '%s' (seed %llu, %d locations to %.1f m, %d tags each)",
                scenario.name.c_str(), static_cast<unsigned long long>(seed), locations, reach,
                options.tags);
  survey.samples.source = source;
  for (const auto& m : data.means)
    survey.samples.samples.push_back({m.distance_m, m.rssi, m.tag_id, 0});
  if (survey.samples.samples.size() < 3)
    throw Error(survey.samples.source, 0, "samples",
                "fewer than 3 locations received above the channel's sensitivity");

  // Reach selection (options.max_loo_error_m): in a tunnel the wall and floor images make the
  // RSSI non-monotone in distance beyond a few metres (e.g. the default scenario: -97 dBm at
  // 7 m, -84 dBm at 9 m), so ranges from far tags are unreliable whatever the model. The
  // closed-form LOO error of an LS-SVM fitted up to a candidate reach (ranging.md) says, from
  // the survey alone, how far the RSSI still tells distances apart; the drive's ground truth
  // plays no part. The result is a range limit for the filters, not a cut of the model.
  survey.usable_range_m = reach;
  std::size_t usable_locations = survey.samples.samples.size();
  if (options.max_loo_error_m > 0.0) {
    double accepted = 0.0;
    for (const double candidate : {1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0, 25.0,
                                   30.0, 40.0, 50.0, 70.0, 100.0}) {
      if (candidate > reach + 1e-9) break;
      ranging::SampleSet subset{survey.samples.source, {}};
      for (const auto& sample : survey.samples.samples) {
        if (sample.distance <= candidate + 1e-9) subset.samples.push_back(sample);
      }
      if (subset.samples.size() < 3) continue;  // too few locations to judge yet
      const auto trial = ranging::fit_lssvm(subset);
      if (!(trial.summary.search_loo_rmse <= options.max_loo_error_m)) break;
      accepted = candidate;
      survey.loo_error_m = trial.summary.search_loo_rmse;
      usable_locations = subset.samples.size();
    }
    if (accepted == 0.0)
      throw Error(survey.samples.source, 0, "max_loo_error_m",
                  "no surveyed reach ranges within the allowed leave-one-out error");
    survey.usable_range_m = accepted;
  }

  // The model itself is fitted on every location: a weak RSSI then maps to a far distance,
  // which the range limit rejects, where a model cut at the reach would clamp it to the
  // reach and pass it (measured on the demo: RFID-EKF 14.6 m RMS against 7.5 m).
  auto fit = ranging::fit_model(options.model, survey.samples);
  survey.statistics = ranging::evaluate(*fit.model, survey.samples.samples);
  survey.summary = fit.summary;
  survey.model = std::shared_ptr<const ranging::RangingModel>(std::move(fit.model));
  char description[400];
  std::snprintf(description, sizeof description,
                "%s model fitted on a %s; ranges usable to %.0f m (leave-one-out distance RMS "
                "%.2f m over the %zu location means within)",
                ranging::to_string(options.model).c_str(), source, survey.usable_range_m,
                survey.loo_error_m, usable_locations);
  survey.description = description;
  if (options.tight_law) {
    survey.tight_law =
        fit_tight_law(scenario, data, reach, survey.reader_height_m, survey.tag_height_m);
  }
  return survey;
}

}  // namespace tagnav::repro
