// simulate, locate, evaluate, estimates I/O and the streaming Estimator: the same library
// calls as `tagnav simulate / locate / evaluate` and `locate --follow` (apps/tagnav/).

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iterator>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <utility>

#include "convert.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/estimators/lane_recognition.hpp"
#include "tagnav/estimators/registry.hpp"
#include "tagnav/estimators/run.hpp"
#include "tagnav/eval/estimates_io.hpp"
#include "tagnav/eval/gnss_gaps.hpp"
#include "tagnav/eval/metrics.hpp"
#include "tagnav/io/event_line.hpp"
#include "tagnav/io/event_stream.hpp"
#include "tagnav/io/plausibility.hpp"
#include "tagnav/sim/scenario.hpp"
#include "tagnav/sim/simulate.hpp"

namespace tagnav::python {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A configuration given as a file path (`is_file`) or as YAML/JSON text named `source`.
YAML::Node config_node(const std::string& config, const std::string& source, bool is_file) {
  if (is_file) return load_config_file(config);
  return parse_config(config, source);
}

SharedDataset simulate_scenario(const sim::Scenario& scenario, std::optional<std::uint64_t> seed) {
  SharedDataset shared;
  py::gil_scoped_release release;
  shared.data =
      std::make_shared<io::Dataset>(sim::simulate(scenario, seed.value_or(scenario.seed)));
  return shared;
}

py::dict stats_to_dict(const eval::ErrorStats& s) {
  py::dict d;
  d["count"] = s.count;
  d["rms"] = s.rms;
  d["mean"] = s.mean;
  d["median"] = s.median;
  d["p95"] = s.p95;
  d["max"] = s.max;
  return d;
}

// `tagnav evaluate --json` as a dict (null -> None), with the per-epoch errors as arrays.
py::dict metrics_to_dict(const eval::Metrics& m) {
  auto stats = [](const eval::ErrorStats& s) -> py::object {
    if (s.count == 0) return py::none();
    return stats_to_dict(s);
  };
  py::dict d;
  d["estimates"] = m.estimates_total;
  d["epochs_scored"] = m.epochs_scored;
  d["outside_truth"] = m.outside_truth;
  d["horizontal_m"] = stats(m.horizontal);
  d["lateral_abs_m"] = stats(m.lateral_abs);
  d["along_abs_m"] = stats(m.along_abs);
  d["lateral_bias_m"] = m.lateral_abs.count ? py::object(py::float_(m.lateral_bias_m)) : py::none();
  d["along_bias_m"] = m.along_abs.count ? py::object(py::float_(m.along_bias_m)) : py::none();
  d["lane_epochs"] = m.lane_epochs;
  d["lane_rate"] = m.lane_epochs ? py::object(py::float_(m.lane_rate)) : py::none();
  d["speed_abs_mps"] = stats(m.speed_abs);
  d["yaw_abs_rad"] = stats(m.yaw_abs);
  d["output_rate_hz"] = m.output_rate_hz;
  d["expected_interval_s"] = m.expected_interval_s;
  d["expected_epochs"] = m.expected_epochs;
  d["fix_availability"] = m.fix_availability;
  d["epochs_without_signal"] = m.epochs_without_signal;
  // NEES and 95 % ellipse coverage of the reported covariance (None without covariance).
  if (m.consistency.epochs == 0) {
    d["consistency"] = py::none();
  } else {
    py::dict c;
    c["epochs"] = m.consistency.epochs;
    c["nees_mean"] = m.consistency.nees_mean;
    c["nees_median"] = m.consistency.nees_median;
    c["coverage_95"] = m.consistency.coverage_95;
    c["expected_coverage"] = 0.95;
    c["non_pd"] = m.consistency.non_pd;
    d["consistency"] = c;
  }

  const auto n = static_cast<py::ssize_t>(m.per_epoch.size());
  py::array_t<double> t(n), horizontal(n), lateral(n), along(n), speed(n), yaw(n), nees(n);
  py::array_t<std::int32_t> lane(n), lane_true(n), signals(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    const auto& e = m.per_epoch[static_cast<std::size_t>(i)];
    t.mutable_data()[i] = e.t;
    horizontal.mutable_data()[i] = e.horizontal_m;
    lateral.mutable_data()[i] = e.has_road ? e.lateral_m : kNaN;
    along.mutable_data()[i] = e.has_road ? e.along_m : kNaN;
    speed.mutable_data()[i] = e.has_speed ? e.speed_error_mps : kNaN;
    yaw.mutable_data()[i] = e.has_yaw ? e.yaw_error_rad : kNaN;
    nees.mutable_data()[i] = e.has_covariance ? e.nees : kNaN;
    lane.mutable_data()[i] = e.lane_estimated;
    lane_true.mutable_data()[i] = e.lane_true;
    signals.mutable_data()[i] = e.signals_used;
  }
  py::dict per_epoch;
  per_epoch["t"] = t;
  per_epoch["horizontal_m"] = horizontal;
  per_epoch["lateral_m"] = lateral;
  per_epoch["along_m"] = along;
  per_epoch["speed_error_mps"] = speed;
  per_epoch["yaw_error_rad"] = yaw;
  per_epoch["lane"] = lane;
  per_epoch["lane_true"] = lane_true;
  per_epoch["signals_used"] = signals;
  per_epoch["nees"] = nees;
  d["per_epoch"] = per_epoch;

  const auto c = static_cast<py::ssize_t>(m.cdf.size());
  py::array_t<double> error(c), fraction(c);
  for (py::ssize_t i = 0; i < c; ++i) {
    error.mutable_data()[i] = m.cdf[static_cast<std::size_t>(i)].first;
    fraction.mutable_data()[i] = m.cdf[static_cast<std::size_t>(i)].second;
  }
  py::dict cdf;
  cdf["error_m"] = error;
  cdf["fraction"] = fraction;
  d["cdf"] = cdf;
  return d;
}

// The streaming estimator: events one at a time or in arrays, estimates as they come (the
// library calls of `tagnav locate --follow`).
class StreamingEstimator {
 public:
  StreamingEstimator(const std::string& method, const SharedDataset& site, const YAML::Node& config,
                     const SharedRangingModel* ranging, const io::StreamGuardOptions& guard)
      : site_(site.data),
        ranging_(ranging != nullptr ? ranging->model : nullptr),
        context_(*site_, ranging_.get()),
        estimator_(estimators::make_estimator(method, context_.context(), config)),
        guard_({&site_->meta, &site_->tags}, guard),
        parser_(&site_->meta) {}

  [[nodiscard]] std::string name() const { return estimator_->name(); }

  // One event: a --follow line ("imu,t,ax,ay,az,gx,gy,gz", ...) or a tuple (kind, values...).
  py::array feed(const py::object& event) {
    ++inputs_;
    std::optional<io::Event> parsed;
    if (py::isinstance<py::str>(event)) {
      const auto result = parser_.parse(event.cast<std::string>());
      if (!result.error.empty()) refuse_malformed(result.error);
      if (!result.event) return estimates_to_array({});  // blank line or comment
      parsed = *result.event;
    } else {
      parsed = event_from_sequence(event);
    }
    std::vector<estimators::Estimate> fresh;
    process(*parsed, fresh);
    return emit(fresh);
  }

  // Many events at once: a Dataset or a mapping {"imu": array, "wheel": ..., "compass": ...,
  // "rfid": ..., "ranges": ..., "gnss": ..., "odometry": ...} (each sorted by time), merged in
  // io::EventStream order as `locate` feeds them.
  static constexpr const char* kStreamKinds[] = {"imu",    "wheel", "compass", "rfid",
                                                 "ranges", "gnss",  "odometry"};
  py::array feed_many(const py::object& arrays) {
    std::shared_ptr<const io::Dataset> batch;
    if (py::isinstance<SharedDataset>(arrays)) {
      batch = arrays.cast<const SharedDataset&>().data;
    } else {
      const auto mapping = arrays.cast<py::dict>();
      for (const auto& item : mapping) {
        const std::string kind = py::str(item.first);
        if (std::find(std::begin(kStreamKinds), std::end(kStreamKinds), kind) ==
            std::end(kStreamKinds))
          throw Error("feed_many", 0, kind,
                      "expected the keys imu, wheel, compass, rfid, ranges, gnss, odometry");
      }
      // The Dataset setters convert and check the arrays (one conversion for both paths).
      const py::object holder = py::cast(SharedDataset{});
      for (const char* kind : kStreamKinds)
        if (mapping.contains(kind)) holder.attr(kind) = mapping[kind];
      batch = holder.cast<const SharedDataset&>().data;
    }
    std::vector<estimators::Estimate> fresh;
    {
      py::gil_scoped_release release;
      for (const io::EventRef event : io::EventStream(*batch)) {
        ++inputs_;
        const io::Event record = event.to_event();
        if (admit(record)) continue;
        estimator_->process(record, fresh);
      }
    }
    return emit(fresh);
  }

  py::array finish() {
    std::vector<estimators::Estimate> fresh;
    if (!finished_) {
      estimator_->finish(fresh);
      finished_ = true;
    }
    return emit(fresh);
  }

  [[nodiscard]] py::array estimates() const { return estimates_to_array(all_); }

  [[nodiscard]] py::dict summary() const {
    estimators::RunSummary s = estimator_->summary();
    // Refused before reaching the estimator, as `locate --follow` counts them.
    if (malformed_ > 0) s.rejected["malformed line"] += malformed_;
    for (const auto& [reason, count] : refused_) s.rejected[reason] += count;
    return summary_to_dict(estimator_->name(), s, inputs_, all_.size(), 0.0);
  }

 private:
  [[noreturn]] void refuse_malformed(const std::string& message) {
    ++malformed_;
    throw Error("<event " + std::to_string(inputs_) + ">", inputs_, "", message);
  }

  // A tuple (kind, t, values...) is the --follow line of the same fields: one parser
  // (io::EventLineParser, as --follow) for every event kind and its messages. Python's str()
  // of a float is its shortest round-trip text, so no value changes on the way.
  io::Event event_from_sequence(const py::object& event) {
    py::sequence items;
    try {
      items = event.cast<py::sequence>();
    } catch (const py::cast_error&) {
      refuse_malformed("expected a line of text or a tuple (kind, t, values...)");
    }
    if (items.size() < 1) refuse_malformed("empty event");
    std::string line;
    for (std::size_t i = 0; i < items.size(); ++i) {
      if (i > 0) line += ',';
      line += py::str(items[i]).cast<std::string>();
    }
    const auto result = parser_.parse(line);
    if (!result.error.empty()) refuse_malformed(result.error);
    if (!result.event) refuse_malformed("empty event");
    return *result.event;
  }

  // Every event passes io::StreamGuard first, as in `locate --follow`: the limits `validate`
  // applies to files, time order and the maximum forward jump. A refused event never reaches
  // the method; it is counted under the guard's reason and raised (feed) or skipped (feed_many).
  std::optional<io::Refusal> admit(const io::Event& event) {
    if (finished_) throw Error("<event>", 0, "", "the estimator has finished; make a new one");
    auto refusal = guard_.admit(event);
    if (refusal) ++refused_[refusal->reason];
    return refusal;
  }

  void process(const io::Event& event, std::vector<estimators::Estimate>& fresh) {
    if (const auto refusal = admit(event)) {
      // Time refusals name their field already ("t = 0.2 goes back in time ...").
      const bool named = refusal->message.starts_with(refusal->field + " ");
      throw Error("<event " + std::to_string(inputs_) + ">", inputs_, named ? "" : refusal->field,
                  refusal->message + "; event skipped");
    }
    estimator_->process(event, fresh);
  }

  py::array emit(std::vector<estimators::Estimate>& fresh) {
    if (context_.road() != nullptr)
      estimators::apply_lane_recognition(*context_.road(), fresh, {}, false);
    all_.insert(all_.end(), fresh.begin(), fresh.end());
    return estimates_to_array(fresh);
  }

  std::shared_ptr<const io::Dataset> site_;
  std::shared_ptr<const ranging::RangingModel> ranging_;
  estimators::DatasetContext context_;
  std::unique_ptr<estimators::Estimator> estimator_;
  std::vector<estimators::Estimate> all_;
  io::StreamGuard guard_;
  io::EventLineParser parser_;  // gnss_wgs84 lines: about the site's origin, as --follow
  std::map<std::string, std::size_t> refused_;  // by the guard: reason -> count
  std::size_t inputs_ = 0, malformed_ = 0;
  bool finished_ = false;
};

}  // namespace

void bind_run(py::module_& m) {
  m.def("method_names", &estimators::method_names, "Names of the methods of this build.");

  m.def(
      "_simulate_file",
      [](const std::filesystem::path& path, std::optional<std::uint64_t> seed) {
        return simulate_scenario(sim::load_scenario(path.string()), seed);
      },
      py::arg("path"), py::arg("seed") = py::none());
  m.def(
      "_simulate_text",
      [](const std::string& text, const std::string& source, std::optional<std::uint64_t> seed) {
        return simulate_scenario(sim::parse_scenario(text, source), seed);
      },
      py::arg("text"), py::arg("source"), py::arg("seed") = py::none());

  m.def(
      "_locate",
      [](const SharedDataset& dataset, const std::string& method, const std::string& config,
         const std::string& config_source, bool config_is_file, const SharedRangingModel* ranging) {
        const YAML::Node node = config_node(config, config_source, config_is_file);
        const auto data = dataset.data;
        const auto model = ranging != nullptr ? ranging->model : nullptr;
        estimators::RunResult run;
        {
          py::gil_scoped_release release;
          const estimators::DatasetContext context(*data, model.get());
          run = estimators::run_method(method, node, *data, context);
        }
        return py::make_tuple(estimates_to_array(run.estimates),
                              summary_to_dict(run.method, run.summary, run.events_total,
                                              run.estimates.size(), run.wall_time_s));
      },
      py::arg("dataset"), py::arg("method"), py::arg("config"), py::arg("config_source"),
      py::arg("config_is_file"), py::arg("ranging").none(true));

  m.def(
      "_evaluate",
      [](const SharedDataset& dataset, const py::object& estimates, const std::string& source,
         bool exclude_ends, std::optional<std::pair<double, double>> window,
         double expected_interval_s, double max_truth_gap_s, bool efficiency,
         const std::optional<std::string>& bound_csv) {
        const auto data = dataset.data;
        if (data->groundtruth.empty())
          throw Error("groundtruth.csv", 0, "", "the dataset has no ground truth to score against");
        const auto rows = estimates_from_object(estimates, source);
        eval::MetricsOptions options;
        options.exclude_ends = exclude_ends;
        options.window = window;
        options.expected_interval_s = expected_interval_s;
        options.max_truth_gap_s = max_truth_gap_s;
        options.validate();
        eval::Metrics metrics;
        {
          py::gil_scoped_release release;
          const estimators::DatasetContext context(*data, nullptr);
          metrics = eval::evaluate(rows, data->groundtruth, context.road(), options);
        }
        py::dict result = metrics_to_dict(metrics);
        // Drift through the GNSS gaps (> 5 s between fixes), as `evaluate --json`.
        result["gnss_gaps"] = py::none();
        if (!data->gnss.empty()) {
          py::list gaps;
          for (const auto& g : eval::gnss_gap_drift(metrics, data->groundtruth, data->gnss)) {
            py::dict gap;
            gap["t_begin_s"] = g.t_begin_s;
            gap["t_end_s"] = g.t_end_s;
            gap["distance_m"] = g.distance_m;
            gap["epochs"] = g.epochs;
            gap["error_begin_m"] = g.error_begin_m;
            gap["error_end_m"] = g.error_end_m;
            gap["error_max_m"] = g.error_max_m;
            gap["growth_m_per_100m"] = std::isfinite(g.growth_m_per_100m)
                                           ? py::object(py::float_(g.growth_m_per_100m))
                                           : py::none();
            gap["worst_m_per_100m"] = std::isfinite(g.worst_m_per_100m)
                                          ? py::object(py::float_(g.worst_m_per_100m))
                                          : py::none();
            gaps.append(gap);
          }
          result["gnss_gaps"] = gaps;
        }
        result["efficiency"] = py::none();
#if TAGNAV_PYTHON_BOUND
        if (efficiency) result["efficiency"] = efficiency_dict(*data, metrics, bound_csv);
#else
        if (bound_csv) throw Error(*bound_csv, 0, "bound", "this build has no bound module");
        static_cast<void>(efficiency);
#endif
        return result;
      },
      py::arg("dataset"), py::arg("estimates"), py::arg("source"), py::arg("exclude_ends"),
      py::arg("window").none(true), py::arg("expected_interval_s"), py::arg("max_truth_gap_s"),
      py::arg("efficiency"), py::arg("bound_csv").none(true));

  m.def(
      "read_estimates",
      [](const std::filesystem::path& path) {
        return estimates_to_array(eval::read_estimates_file(path.string()));
      },
      py::arg("path"),
      "Reads estimates.csv into a structured array (NaN = absent value, lane -1 = none).");
  m.def(
      "write_estimates",
      [](const py::object& estimates, const std::filesystem::path& path) {
        eval::write_estimates_file(path.string(), estimates_from_object(estimates, "estimates"));
      },
      py::arg("estimates"), py::arg("path"),
      "Writes estimates (structured array or mapping of columns) as the CLI's estimates.csv.");
  m.def("estimates_dtype", &estimates_dtype, "The dtype of estimate arrays.");

  py::class_<StreamingEstimator>(m, "_Estimator")
      .def(py::init([](const std::string& method, const SharedDataset& site,
                       const std::string& config, const std::string& config_source,
                       bool config_is_file, const SharedRangingModel* ranging,
                       double max_time_jump_s) {
             io::StreamGuardOptions guard;
             guard.max_time_jump_s = max_time_jump_s;
             try {
               guard.validate();
             } catch (const Error&) {
               throw Error("", 0, "max_time_jump_s", "must be a finite number of seconds > 0");
             }
             return new StreamingEstimator(
                 method, site, config_node(config, config_source, config_is_file), ranging, guard);
           }),
           py::arg("method"), py::arg("site"), py::arg("config"), py::arg("config_source"),
           py::arg("config_is_file"), py::arg("ranging").none(true),
           py::arg("max_time_jump_s") = io::StreamGuardOptions{}.max_time_jump_s)
      .def_property_readonly("name", &StreamingEstimator::name)
      .def("feed", &StreamingEstimator::feed, py::arg("event"))
      .def("feed_many", &StreamingEstimator::feed_many, py::arg("arrays"))
      .def("finish", &StreamingEstimator::finish)
      .def("estimates", &StreamingEstimator::estimates)
      .def("summary", &StreamingEstimator::summary);
}

}  // namespace tagnav::python
