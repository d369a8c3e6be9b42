#pragma once
// Internal to the Song reproduction (src/repro/song*.cpp): one simulated drive per
// (scenario, seed) with every method of an experiment run on it, the in-tunnel scoring window,
// the LS-SVM ranging model each seed's drives use, and the mean/min/max summary over seeds.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "tagnav/estimators/estimator.hpp"
#include "tagnav/eval/metrics.hpp"
#include "tagnav/ranging/ranging_model.hpp"
#include "tagnav/report/figure.hpp"
#include "tagnav/repro/experiment.hpp"

namespace tagnav::repro::song {

/// Counts finished jobs of the whole run and reports them through ReproOptions::progress,
/// one call at a time (jobs finish on worker threads).
class ProgressCounter {
 public:
  ProgressCounter(const ReproProgress& progress, std::size_t total_jobs)
      : progress_(progress), total_(total_jobs) {}
  void job_done(std::string_view experiment) {
    const std::lock_guard lock(mutex_);
    ++done_;
    if (progress_ && total_ > 0) {
      progress_(experiment, static_cast<double>(done_) / static_cast<double>(total_));
    }
  }

 private:
  const ReproProgress& progress_;
  std::size_t total_ = 0;
  std::size_t done_ = 0;
  std::mutex mutex_;
};

/// Tag layout a drive uses: the preset's own (S Fig. 3 walls, 42 tags in the straight tunnel)
/// or S §5.1's clustered layout (Fig. 4/9, 16 tags), swapped in for FUKF.
enum class Layout { kPreset, kClustered };

/// One simulated drive and the methods run on it.
struct DriveJob {
  std::string preset;  ///< scenarios/<preset>.yaml (embedded)
  Layout layout = Layout::kPreset;
  std::uint64_t seed = 1;
  /// Method names, each optionally followed by a space and a YAML map of options merged into
  /// its configuration ("multilateration {max_iterations: 0}").
  std::vector<std::string> methods;
  bool keep_series = false;  ///< keep per-epoch errors and raw wheel errors (Fig. 16)
  /// YAML map of options merged into the configuration of the methods that use the vehicle
  /// sensors (dr, fusion-ekf, fukf); empty = none, the paper's settings. Only the
  /// beyond-the-paper ablations set it (the `nonholonomic` experiment).
  std::string vehicle_method_options;
};

/// One method's result on one drive.
struct MethodOutcome {
  std::string method;
  eval::Metrics in_tunnel;  ///< scored inside the tunnel window only (no per-epoch data)
  /// Only with keep_series: per-epoch errors over the whole drive (Fig. 16 time line).
  std::vector<eval::EpochError> series;
};

/// Raw wheel speed error against the truth (S Fig. 16's "raw sensor data").
struct WheelErrors {
  std::vector<double> t, error_mps;  ///< with keep_series only (whole drive)
  double in_tunnel_rms_mps = 0.0;
  double in_tunnel_max_abs_mps = 0.0;
  std::size_t in_tunnel_count = 0;
};

struct DriveOutcome {
  std::pair<double, double> window{0.0, 0.0};  ///< in-tunnel segment [s]
  std::size_t tags = 0;
  std::vector<MethodOutcome> methods;  ///< in job.methods order
  WheelErrors wheel;
};

/// The scoring window: from the first to the last ground-truth time at which the vehicle is
/// between the first and the last tag station of the road (S §6.3.1 scores "in the tunnel",
/// 7-68 s of its drive; our presets have their own timing, so the window is derived the same
/// way). The whole drive when the dataset has no road or no tags.
[[nodiscard]] std::pair<double, double> in_tunnel_window(const std::vector<double>& truth_t,
                                                         const std::vector<double>& truth_station,
                                                         double first_tag_station,
                                                         double last_tag_station);

/// The RSS -> distance model of one seed's drives: LS-SVM (S §3) fitted on the tunnel
/// calibration channel's location means (S §6.1 protocol), as S trains it offline in the
/// environment it is used in.
[[nodiscard]] std::shared_ptr<const ranging::RangingModel> tunnel_ranging_model(std::uint64_t seed);

/// Simulates the job's drive once and runs each method on it with its default configuration
/// (S states no filter settings), except that the methods that dead-reckon with the in-vehicle
/// sensors (`dr`, `fusion-ekf`, `fukf`) start from the truth at the first sample (S §6.3.1:
/// GPS is available outside the tunnel, where every drive starts).
[[nodiscard]] DriveOutcome run_drive(const DriveJob& job, const ranging::RangingModel& ranging);

/// Mean and spread over seeds of one figure.
struct Spread {
  double mean = 0.0, min = 0.0, max = 0.0;
  std::size_t count = 0;  ///< finite values summarised (NaN values are skipped)
};
[[nodiscard]] Spread spread(const std::vector<double>& values);

/// Series helpers for the bar-like figures: x = 1..n, y = mean with the min..max band.
[[nodiscard]] report::Series spread_series(const std::string& name, const std::vector<double>& x,
                                           const std::vector<Spread>& values);
[[nodiscard]] report::Series published_series(const std::string& name, const std::vector<double>& x,
                                              const std::vector<double>& values);

}  // namespace tagnav::repro::song
