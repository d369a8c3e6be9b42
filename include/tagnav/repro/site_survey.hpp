#pragma once
/// \file
/// A simulated site survey: S §6.1's calibration protocol (a reader and tags on stands, a
/// series of fixed distances, the mean RSSI of each location) run in a scenario's own channel
/// and mounting heights, and a ranging model fitted to it. It is what a user does on a real
/// site before `tagnav calibrate` and `tagnav locate --ranging`; `tagnav demo` does it so that
/// the ranging-based methods work on a model of the channel they drive in, not on a generic
/// default. S's own protocol stops at 9 m; a survey for a 40 m channel (T) needs to go
/// further, hence the distance series here.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "tagnav/estimators/tight_calibration.hpp"
#include "tagnav/ranging/calibration.hpp"
#include "tagnav/ranging/ranging_model.hpp"
#include "tagnav/sim/scenario.hpp"

namespace tagnav::repro {

struct SiteSurveyOptions {
  /// Farthest surveyed distance [m]; 0 = min(channel max range, 30 m) (30 m is the Song
  /// methods' default range limit, song_common.hpp max_range_m). Otherwise in (step_m, 1000].
  double max_distance_m = 0.0;
  double step_m = 0.5;       ///< distance step from step_m on [m], in (0, 10]
  int tags = 4;              ///< tags per location (S §6.1: 4), >= 1
  double duration_s = 60.0;  ///< readings per location at 1 Hz [s] (S: 300), > 0
  ranging::ModelKind model = ranging::ModelKind::kLssvm;  ///< S §3's model by default
  /// Usable reach (SiteSurvey::usable_range_m, a range limit for the filters): the farthest
  /// candidate reach at which an LS-SVM fitted on the locations up to it has a leave-one-out
  /// distance RMS (closed form) within this [m] — half a 3.5 m lane: a range worse than that
  /// cannot tell lanes apart. Candidates: 1, 2, .. 6, 8, 10, 12, 15, 20, 25, 30, 40 .. m; the
  /// scan stops at the first that fails. 0 = the whole survey reach. >= 0. The model itself is
  /// always fitted on every location.
  double max_loo_error_m = 1.75;
  /// Also fit `tight`'s RSSI law (SiteSurvey::tight_law) to the survey's raw readings: the
  /// log-distance law, and the image law where the road is a tunnel (walls and a ceiling),
  /// chosen by SurveyLawKind::kAuto's residual rule (docs/accuracy.md, protocol).
  bool tight_law = false;
  void validate() const;  ///< throws tagnav::Error
};

/// The survey's outcome.
struct SiteSurvey {
  std::shared_ptr<const ranging::RangingModel> model;
  ranging::SampleSet samples;         ///< every location mean (the model's training set)
  ranging::FitStatistics statistics;  ///< the model on its training set
  ranging::FitSummary summary;        ///< what the fit did (γ, σ for the LS-SVM)
  double usable_range_m = 0.0;        ///< range limit for the filters (options) [m]
  double loo_error_m = 0.0;           ///< LS-SVM leave-one-out distance RMS up to it [m]
  double reader_height_m = 0.0;       ///< mean antenna height of the scenario's vehicle
  double tag_height_m = 0.0;          ///< mounting height of the scenario's first tag layout
  std::string description;            ///< one line for reports
  /// `tight`'s law fitted to every raw reading of the survey within its reach (options
  /// .tight_law; each reading, not the location means, so that its residual σ is the
  /// per-reading σ the filter needs); its config block is estimators::tight::survey_law_config.
  std::optional<estimators::tight::SurveyLaw> tight_law;
};

/// Surveys `scenario`'s channel with `seed` (the survey's own random stream: it shares no
/// draw with a drive simulated from the same seed) and fits options.model. Throws
/// tagnav::Error on invalid options or an unusable survey (e.g. no reading above sensitivity).
[[nodiscard]] SiteSurvey survey_site(const sim::Scenario& scenario, std::uint64_t seed,
                                     const SiteSurveyOptions& options = {});

}  // namespace tagnav::repro
