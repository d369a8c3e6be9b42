#include "convert.hpp"

#include <cmath>
#include <limits>
#include <optional>

#include "tagnav/core/error.hpp"

namespace tagnav::python {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A present optional column value, or NaN.
double optional_value(const double* values, std::size_t i) {
  return values == nullptr ? kNaN : values[i];
}

}  // namespace

py::dtype estimates_dtype() { return py::dtype::of<EstimateRow>(); }

py::array estimates_to_array(const std::vector<estimators::Estimate>& estimates) {
  py::array_t<EstimateRow> array(static_cast<py::ssize_t>(estimates.size()));
  EstimateRow* rows = array.mutable_data();
  for (std::size_t i = 0; i < estimates.size(); ++i) {
    const auto& e = estimates[i];
    EstimateRow& row = rows[i];
    row.t = e.t;
    row.x = e.position.x();
    row.y = e.position.y();
    row.z = e.position.z();
    row.vx = e.has_velocity ? e.velocity.x() : kNaN;
    row.vy = e.has_velocity ? e.velocity.y() : kNaN;
    row.yaw = e.has_yaw ? e.yaw : kNaN;
    row.cov_xx = e.has_covariance ? e.covariance(0, 0) : kNaN;
    row.cov_xy = e.has_covariance ? e.covariance(0, 1) : kNaN;
    row.cov_yy = e.has_covariance ? e.covariance(1, 1) : kNaN;
    row.lane = e.lane;
    row.lane_prob = e.lane_prob;
    row.signals_used = e.signals_used;
  }
  return array;
}

bool has_column(const py::object& object, const char* name) {
  if (py::isinstance<py::array>(object)) {
    const py::object names = object.attr("dtype").attr("names");
    if (names.is_none()) return false;
    return py::cast<py::tuple>(names).contains(py::str(name));
  }
  return object.attr("__contains__")(py::str(name)).cast<bool>();
}

template <class T>
py::array_t<T, py::array::c_style | py::array::forcecast> column(const py::object& object,
                                                                 const char* name,
                                                                 const std::string& source,
                                                                 std::size_t expected_size) {
  if (!has_column(object, name)) throw Error(source, 0, name, "missing column");
  py::array_t<T, py::array::c_style | py::array::forcecast> values;
  try {
    values = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(
        object.attr("__getitem__")(py::str(name)));
  } catch (const py::error_already_set& e) {
    throw Error(source, 0, name, std::string("cannot read the column: ") + e.what());
  }
  if (!values) throw Error(source, 0, name, "expected a numeric 1-D array");
  if (values.ndim() != 1) throw Error(source, 0, name, "expected a 1-D array");
  if (expected_size != static_cast<std::size_t>(-1) &&
      static_cast<std::size_t>(values.shape(0)) != expected_size) {
    throw Error(source, 0, name,
                "has " + std::to_string(values.shape(0)) + " rows, expected " +
                    std::to_string(expected_size) + " (as the other columns)");
  }
  return values;
}

template py::array_t<double, py::array::c_style | py::array::forcecast> column<double>(
    const py::object&, const char*, const std::string&, std::size_t);
template py::array_t<std::int32_t, py::array::c_style | py::array::forcecast> column<std::int32_t>(
    const py::object&, const char*, const std::string&, std::size_t);
template py::array_t<std::int64_t, py::array::c_style | py::array::forcecast> column<std::int64_t>(
    const py::object&, const char*, const std::string&, std::size_t);
template py::array_t<std::uint64_t, py::array::c_style | py::array::forcecast>
column<std::uint64_t>(const py::object&, const char*, const std::string&, std::size_t);

std::size_t column_size(const py::object& object, const char* name, const std::string& source) {
  return static_cast<std::size_t>(column<double>(object, name, source).shape(0));
}

std::vector<estimators::Estimate> estimates_from_object(const py::object& object,
                                                        const std::string& source) {
  const std::size_t n = column_size(object, "t", source);
  const auto t = column<double>(object, "t", source, n);
  const auto x = column<double>(object, "x", source, n);
  const auto y = column<double>(object, "y", source, n);
  // Optional columns stay alive in these holders while their pointers are read.
  std::vector<py::array_t<double, py::array::c_style | py::array::forcecast>> holders;
  auto optional = [&](const char* name) -> const double* {
    if (!has_column(object, name)) return nullptr;
    holders.push_back(column<double>(object, name, source, n));
    return holders.back().data();
  };
  const double* z = optional("z");
  const double* vx = optional("vx");
  const double* vy = optional("vy");
  const double* yaw = optional("yaw");
  const double* cxx = optional("cov_xx");
  const double* cxy = optional("cov_xy");
  const double* cyy = optional("cov_yy");
  const double* lane_prob = optional("lane_prob");
  // optional: a default-constructed array_t is a valid empty array, not "no column".
  std::optional<py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>> lane, signals;
  if (has_column(object, "lane")) lane = column<std::int64_t>(object, "lane", source, n);
  if (has_column(object, "signals_used"))
    signals = column<std::int64_t>(object, "signals_used", source, n);

  std::vector<estimators::Estimate> estimates(n);
  for (std::size_t i = 0; i < n; ++i) {
    auto& e = estimates[i];
    e.t = t.data()[i];
    e.position = {x.data()[i], y.data()[i], z ? z[i] : 0.0};
    if (!std::isfinite(e.t) || !e.position.allFinite())
      throw Error(source, i + 1, "t/x/y/z", "expected finite numbers");
    const double ve = optional_value(vx, i), vn = optional_value(vy, i);
    if (std::isnan(ve) != std::isnan(vn))
      throw Error(source, i + 1, "vx/vy", "velocity must be given in both columns or neither");
    if (!std::isnan(ve)) {
      e.has_velocity = true;
      e.velocity = {ve, vn};
    }
    if (!std::isnan(optional_value(yaw, i))) {
      e.has_yaw = true;
      e.yaw = yaw[i];
    }
    const double xx = optional_value(cxx, i), xy = optional_value(cxy, i),
                 yy = optional_value(cyy, i);
    const int given = int{!std::isnan(xx)} + int{!std::isnan(xy)} + int{!std::isnan(yy)};
    if (given != 0 && given != 3)
      throw Error(source, i + 1, "cov_xx/cov_xy/cov_yy",
                  "covariance must be given in all three columns or none");
    if (given == 3) {
      e.has_covariance = true;
      e.covariance << xx, xy, xy, yy;
    }
    if (lane) {
      const std::int64_t value = lane->data()[i];
      if (value < -1 || value > 1000)
        throw Error(source, i + 1, "lane", "expected a lane index >= 0 (or -1 for none)");
      e.lane = static_cast<int>(value);
    }
    if (lane_prob != nullptr && !std::isnan(lane_prob[i])) e.lane_prob = lane_prob[i];
    if (signals) e.signals_used = static_cast<int>(signals->data()[i]);
    if (i > 0 && e.t < estimates[i - 1].t)
      throw Error(source, i + 1, "t", "estimates must be in non-decreasing time");
  }
  return estimates;
}

YAML::Node parse_config(const std::string& text, const std::string& source) {
  YAML::Node node;
  try {
    node = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw Error(source, static_cast<std::size_t>(e.mark.line + 1), "", e.msg);
  }
  if (node.IsNull()) return YAML::Node(YAML::NodeType::Map);
  // The CLI's message for a --config file that is not a map (apps/tagnav/cmd_locate.cpp).
  if (!node.IsMap())
    throw Error(source, 1, "", "a method configuration must be a YAML map of options");
  return node;
}

YAML::Node load_config_file(const std::string& path) {
  try {
    YAML::Node node = YAML::LoadFile(path);
    if (node.IsNull()) return YAML::Node(YAML::NodeType::Map);
    if (!node.IsMap())
      throw Error(path, 1, "", "a method configuration must be a YAML map of options");
    return node;
  } catch (const YAML::BadFile&) {
    throw Error(path, 0, "--config", "cannot open the file");
  } catch (const YAML::Exception& e) {
    throw Error(path, static_cast<std::size_t>(e.mark.line + 1), "", e.msg);
  }
}

py::dict summary_to_dict(const std::string& method, const estimators::RunSummary& s,
                         std::size_t events_total, std::size_t estimates, double wall_time_s) {
  py::dict ignored, rejected;
  for (const auto& [reason, count] : s.ignored) ignored[py::str(reason)] = count;
  for (const auto& [reason, count] : s.rejected) rejected[py::str(reason)] = count;
  py::dict d;
  d["method"] = method;
  d["events_total"] = events_total;
  d["events_used"] = s.events_used;
  d["ignored"] = ignored;
  d["rejected"] = rejected;
  d["estimates"] = estimates;
  d["epochs_without_fix"] = s.epochs_without_fix;
  d["wall_time_s"] = wall_time_s;
  return d;
}

}  // namespace tagnav::python
