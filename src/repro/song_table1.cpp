// S Table 1: LS-SVM vs the propagation model in S §6.1's three calibration channels.
//
// Reading of the unit (SPEC §5.2): S calls the figures "RSS fitting errors" without a unit.
// Read as residuals on S's normalised 0-255 RSS scale, the paper's numbers are consistent with
// the spread of four tags' 5-minute means (a few units) and with the ripple a multipath
// channel puts on a log-linear law (about twice that); read as metres they would be errors
// of 4-10 m at distances of 0.1-9 m, larger than most of the distances themselves. So the
// primary columns are RSS residuals (measured - fitted) in 0-255 units on the fitted location
// means (S: "the average value of RSS is considered as the true RSS value of this location"),
// of the curve each method fits to the RSS-distance relationship (S §6.1: "we fit the curve
// that shows the relationship of RSS with distance ... using LSSVM", Fig. 6): for the LS-SVM
// that is S eq. (1)-(9) with distance as input and RSS as output. The RSS -> distance LS-SVM
// the estimators use (S §3) is scored in metres beside it, and its RSS residual through the
// numerical inverse is given too (regression of d on r is not the inverse of r on d where
// the curve is flat, so that figure is larger).
// A least-squares fit has ~zero mean residual on its own data, while S's means are 1-2 units:
// we also score each model on an independent second session (other tags, other placements).
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "song_experiments.hpp"
#include "tagnav/ranging/calibration.hpp"
#include "tagnav/repro/parallel.hpp"
#include "tagnav/sim/calibration.hpp"

namespace tagnav::repro::song {
namespace {

// The independent session's seed is the drive seed plus this (the streams of two seeds are
// unrelated; a fixed offset keeps the pairing reproducible).
constexpr std::uint64_t kSecondSessionSeedOffset = 1'000'003;

struct Site {
  sim::CalibrationSite site;
  const char* name;
  // S Table 1 (0-255 units in our reading): LS-SVM mean, STD; propagation mean, STD.
  double lssvm_mean, lssvm_std, prop_mean, prop_std;
};
constexpr std::array<Site, 3> kSites{{
    {sim::CalibrationSite::kLaboratory, "laboratory", 0.97, 4.07, 1.81, 8.19},
    {sim::CalibrationSite::kOutdoor, "outdoor test site", 0.75, 3.13, -1.55, 8.28},
    {sim::CalibrationSite::kTunnel, "tunnel", 1.17, 5.52, 2.37, 10.43},
}};

struct ModelFigures {
  double fit_mean = 0, fit_std = 0;      // RSS residual on the training means
  double test_mean = 0, test_std = 0;    // RSS residual on the second session
  double dist_mean = 0, dist_std = 0;    // distance error on the training means [m]
  double tdist_mean = 0, tdist_std = 0;  // distance error on the second session [m]
};
struct SiteSeed {
  ModelFigures lssvm, propagation;
  double inverse_std = 0;  // RSS residual STD of the RSS -> distance LS-SVM via its inverse
};

// The same samples with distance as the input and RSS as the output (the LS-SVM fitters
// regress the `distance` field on the `rssi` field).
ranging::SampleSet swapped(const ranging::SampleSet& set) {
  ranging::SampleSet out;
  out.source = set.source + " (RSS as a function of distance)";
  for (const auto& s : set.samples) out.samples.push_back({s.rssi, s.distance, s.tag_id, s.line});
  return out;
}

ranging::SampleSet sample_set(const sim::CalibrationData& data, const std::string& source) {
  ranging::SampleSet set;
  set.source = source;
  for (const auto& m : data.means) set.samples.push_back({m.distance_m, m.rssi, m.tag_id, 0});
  return set;
}

ModelFigures figures(const ranging::ModelComparison& c) {
  return {c.train.rssi_residual.mean, c.train.rssi_residual.std,   c.test.rssi_residual.mean,
          c.test.rssi_residual.std,   c.train.distance_error.mean, c.train.distance_error.std,
          c.test.distance_error.mean, c.test.distance_error.std};
}

SiteSeed run_site(const Site& site, std::uint64_t seed) {
  sim::CalibrationOptions options;
  options.site = site.site;
  options.seed = seed;
  const auto train =
      sample_set(sim::generate_calibration_samples(options), std::string(site.name) + " session 1");
  options.seed = seed + kSecondSessionSeedOffset;
  const auto test =
      sample_set(sim::generate_calibration_samples(options), std::string(site.name) + " session 2");
  const auto compared = ranging::compare_models(
      train, test, {ranging::ModelKind::kLssvm, ranging::ModelKind::kLogDistance});
  SiteSeed out{figures(compared[0]), figures(compared[1]), compared[0].train.rssi_residual.std};
  // RSS residual of the LS-SVM curve RSS(d): measured - fitted, the sign of the log-distance
  // model's rssi_residual (the fitter reports fitted - measured as its "distance error").
  const auto forward =
      ranging::compare_models(swapped(train), swapped(test), {ranging::ModelKind::kLssvm})[0];
  out.lssvm.fit_mean = -forward.train.distance_error.mean;
  out.lssvm.fit_std = forward.train.distance_error.std;
  out.lssvm.test_mean = -forward.test.distance_error.mean;
  out.lssvm.test_std = forward.test.distance_error.std;
  return out;
}

template <class Get>
Spread over_seeds(const std::vector<SiteSeed>& runs, Get get) {
  std::vector<double> values;
  values.reserve(runs.size());
  for (const auto& r : runs) values.push_back(get(r));
  return spread(values);
}

}  // namespace

std::size_t table1_job_count(const ReproOptions& options) {
  return kSites.size() * options.seeds.size();
}

void run_table1(const ReproOptions& options, ProgressCounter& progress,
                report::ExperimentReport& out) {
  const std::size_t n_seeds = options.seeds.size();
  std::vector<SiteSeed> results(kSites.size() * n_seeds);
  parallel_for(results.size(), options.threads, [&](std::size_t i) {
    results[i] = run_site(kSites[i / n_seeds], options.seeds[i % n_seeds]);
    progress.job_done("table1");
  });

  report::Table table;
  table.id = "song_table1";
  table.title = "S Table 1: RSS fitting errors, LS-SVM vs propagation model (0-255 RSS units)";
  table.columns = {"situation",
                   "LS-SVM mean",
                   "LS-SVM STD",
                   "LS-SVM STD min",
                   "LS-SVM STD max",
                   "LS-SVM mean (published)",
                   "LS-SVM STD (published)",
                   "propagation mean",
                   "propagation STD",
                   "propagation STD min",
                   "propagation STD max",
                   "propagation mean (published)",
                   "propagation STD (published)",
                   "STD ratio propagation/LS-SVM",
                   "STD ratio (published)"};
  report::Table session;
  session.id = "song_table1_second_session";
  session.title =
      "S Table 1, models scored on an independent second session; RSS residuals (0-255) and "
      "distance errors [m]";
  session.columns = {"situation",
                     "LS-SVM RSS mean",
                     "LS-SVM RSS STD",
                     "propagation RSS mean",
                     "propagation RSS STD",
                     "LS-SVM distance mean [m] (fit)",
                     "LS-SVM distance STD [m] (fit)",
                     "propagation distance mean [m] (fit)",
                     "propagation distance STD [m] (fit)",
                     "LS-SVM distance mean [m]",
                     "LS-SVM distance STD [m]",
                     "propagation distance mean [m]",
                     "propagation distance STD [m]",
                     "LS-SVM RSS->distance, RSS STD via inverse (fit)"};

  report::Figure figure;
  figure.id = "song_table1_std";
  figure.title = "S Table 1: STD of the RSS fitting error per situation";
  figure.x_label = "situation (1 laboratory, 2 outdoor test site, 3 tunnel)";
  figure.y_label = "RSS residual STD [0-255 units]";
  std::vector<double> x;
  std::vector<Spread> lssvm_std, prop_std;
  std::vector<double> pub_lssvm, pub_prop;

  for (std::size_t s = 0; s < kSites.size(); ++s) {
    const std::vector<SiteSeed> runs(
        results.begin() + static_cast<std::ptrdiff_t>(s * n_seeds),
        results.begin() + static_cast<std::ptrdiff_t>((s + 1) * n_seeds));
    const Site& site = kSites[s];
    const Spread l_mean = over_seeds(runs, [](const SiteSeed& r) { return r.lssvm.fit_mean; });
    const Spread l_std = over_seeds(runs, [](const SiteSeed& r) { return r.lssvm.fit_std; });
    const Spread p_mean =
        over_seeds(runs, [](const SiteSeed& r) { return r.propagation.fit_mean; });
    const Spread p_std = over_seeds(runs, [](const SiteSeed& r) { return r.propagation.fit_std; });
    const Spread ratio =
        over_seeds(runs, [](const SiteSeed& r) { return r.propagation.fit_std / r.lssvm.fit_std; });
    table.rows.push_back({site.name, l_mean.mean, l_std.mean, l_std.min, l_std.max, site.lssvm_mean,
                          site.lssvm_std, p_mean.mean, p_std.mean, p_std.min, p_std.max,
                          site.prop_mean, site.prop_std, ratio.mean,
                          site.prop_std / site.lssvm_std});
    auto mean_of = [&](auto get) { return over_seeds(runs, get).mean; };
    session.rows.push_back({site.name, mean_of([](const SiteSeed& r) { return r.lssvm.test_mean; }),
                            mean_of([](const SiteSeed& r) { return r.lssvm.test_std; }),
                            mean_of([](const SiteSeed& r) { return r.propagation.test_mean; }),
                            mean_of([](const SiteSeed& r) { return r.propagation.test_std; }),
                            mean_of([](const SiteSeed& r) { return r.lssvm.dist_mean; }),
                            mean_of([](const SiteSeed& r) { return r.lssvm.dist_std; }),
                            mean_of([](const SiteSeed& r) { return r.propagation.dist_mean; }),
                            mean_of([](const SiteSeed& r) { return r.propagation.dist_std; }),
                            mean_of([](const SiteSeed& r) { return r.lssvm.tdist_mean; }),
                            mean_of([](const SiteSeed& r) { return r.lssvm.tdist_std; }),
                            mean_of([](const SiteSeed& r) { return r.propagation.tdist_mean; }),
                            mean_of([](const SiteSeed& r) { return r.propagation.tdist_std; }),
                            mean_of([](const SiteSeed& r) { return r.inverse_std; })});
    x.push_back(static_cast<double>(s + 1));
    lssvm_std.push_back(l_std);
    prop_std.push_back(p_std);
    pub_lssvm.push_back(site.lssvm_std);
    pub_prop.push_back(site.prop_std);
  }
  const std::string seeds_text = std::to_string(n_seeds) + " seed" + (n_seeds == 1 ? "" : "s");
  table.caption =
      "Simulated S §6.1 protocol (45 locations 0.1-9 m, 4 tags, 300 readings each, one mean "
      "per location and tag = 180 training points) in each calibration channel "
      "(`sim::calibration_channel`). LS-SVM (S eq. 1-9, (γ, σ) by closed-form LOO) fitted to "
      "the RSS-distance curve with distance as input; "
      "propagation model: log-distance law fitted by least squares (the Friis form with a "
      "fitted exponent: on a normalised 0-255 scale n = 2 has no physical meaning). Errors are "
      "RSS residuals r - r_model(d) on the training means; mean over " +
      seeds_text +
      ", min/max the spread. Our means are ~0 by "
      "construction of a least-squares fit; S's non-zero means are not reproduced (see the "
      "second-session table).";
  session.caption =
      "Each model fitted on session 1 (as in the main table) and scored on an independent "
      "session 2 (other seed: other tags' r(1), other placements and fading). Distance errors "
      "d_model(r) - d of the RSS -> distance LS-SVM the estimators use and of the inverted "
      "log-distance law, on session 1 (fit) and session 2; last column: that LS-SVM's RSS "
      "residual through its numerical inverse. Mean over " +
      seeds_text + ".";
  figure.series.push_back(spread_series("LS-SVM (tagnav)", x, lssvm_std));
  figure.series.push_back(spread_series("propagation model (tagnav)", x, prop_std));
  figure.series.push_back(published_series("LS-SVM (S Table 1, published)", x, pub_lssvm));
  figure.series.push_back(
      published_series("propagation model (S Table 1, published)", x, pub_prop));
  figure.caption = "STD of the RSS fitting error, mean over " + seeds_text +
                   " with the min..max band, beside S Table 1.";
  out.tables.push_back(std::move(table));
  out.tables.push_back(std::move(session));
  out.figures.push_back(std::move(figure));
  out.messages.push_back(
      "S Table 1 read as RSS residuals on S's normalised 0-255 scale (SPEC §5.2): in metres the "
      "published STDs (3-10) would exceed most calibration distances (0.1-9 m).");
  out.messages.push_back(
      "S Table 1's LS-SVM margin over the propagation model is not largest in the tunnel in S's "
      "own numbers (STD difference 4.12 / 5.15 / 4.91, ratio 2.01 / 2.65 / 1.89); what they show "
      "is the propagation model worst in the tunnel (10.43).");
}

}  // namespace tagnav::repro::song
