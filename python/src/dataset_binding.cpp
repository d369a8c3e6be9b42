// tagnav.Dataset: a dataset directory in memory (docs/dataset-format.md) with its records as
// read-only numpy structured arrays that view the C++ vectors without a copy.

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>

#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <utility>

#include "convert.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/io/dataset_io.hpp"
#include "tagnav/io/groundtruth.hpp"

namespace tagnav::python {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// One row of the tags array: tags.csv's columns (NaN = r1 / tx_interval_s not given).
struct TagRow {
  std::uint64_t tag_id;
  double x, y, z, r1, tx_interval_s;
  std::int32_t boundary;
};

// Byte offset of a member inside its record.
template <class Record>
py::int_ offset(const Record& record, const void* member) {
  return py::int_(static_cast<const char*>(member) - reinterpret_cast<const char*>(&record));
}

// The dtypes live for the whole process (deliberately never freed: a static py::object would
// be released after the interpreter has shut down).
const py::dtype& record_dtype(const py::tuple& names, const py::tuple& formats,
                              const py::tuple& offsets, std::size_t itemsize) {
  return *new py::dtype(py::list(names), py::list(formats), py::list(offsets),
                        static_cast<py::ssize_t>(itemsize));
}

// The dtypes below describe the C++ records field by field, so an array can view the vectors.
const py::dtype& rfid_dtype() {
  static const py::dtype& dtype = []() -> const py::dtype& {
    const io::RfidRecord r{};
    return record_dtype(py::make_tuple("t", "antenna", "tag_id", "rssi"),
                        py::make_tuple("<f8", "<i4", "<u8", "<f8"),
                        py::make_tuple(offset(r, &r.t), offset(r, &r.antenna), offset(r, &r.tag_id),
                                       offset(r, &r.rssi)),
                        sizeof(io::RfidRecord));
  }();
  return dtype;
}

const py::dtype& imu_dtype() {
  static_assert(sizeof(Eigen::Vector3d) == 3 * sizeof(double), "Vector3d is 3 packed doubles");
  static const py::dtype& dtype = []() -> const py::dtype& {
    const io::ImuRecord r{};
    return record_dtype(
        py::make_tuple("t", "ax", "ay", "az", "gx", "gy", "gz"),
        py::make_tuple("<f8", "<f8", "<f8", "<f8", "<f8", "<f8", "<f8"),
        py::make_tuple(offset(r, &r.t), offset(r, r.accel.data()), offset(r, r.accel.data() + 1),
                       offset(r, r.accel.data() + 2), offset(r, r.gyro.data()),
                       offset(r, r.gyro.data() + 1), offset(r, r.gyro.data() + 2)),
        sizeof(io::ImuRecord));
  }();
  return dtype;
}

const py::dtype& wheel_dtype() {
  static const py::dtype& dtype = []() -> const py::dtype& {
    const io::WheelRecord r{};
    return record_dtype(py::make_tuple("t", "speed"), py::make_tuple("<f8", "<f8"),
                        py::make_tuple(offset(r, &r.t), offset(r, &r.speed)),
                        sizeof(io::WheelRecord));
  }();
  return dtype;
}

const py::dtype& compass_dtype() {
  static const py::dtype& dtype = []() -> const py::dtype& {
    const io::CompassRecord r{};
    return record_dtype(py::make_tuple("t", "yaw"), py::make_tuple("<f8", "<f8"),
                        py::make_tuple(offset(r, &r.t), offset(r, &r.yaw)),
                        sizeof(io::CompassRecord));
  }();
  return dtype;
}

const py::dtype& groundtruth_dtype() {
  static const py::dtype& dtype = []() -> const py::dtype& {
    const io::GroundTruthRecord r{};
    return record_dtype(
        py::make_tuple("t", "x", "y", "z", "yaw", "speed", "lane"),
        py::make_tuple("<f8", "<f8", "<f8", "<f8", "<f8", "<f8", "<i4"),
        py::make_tuple(offset(r, &r.t), offset(r, r.position.data()),
                       offset(r, r.position.data() + 1), offset(r, r.position.data() + 2),
                       offset(r, &r.yaw), offset(r, &r.speed), offset(r, &r.lane)),
        sizeof(io::GroundTruthRecord));
  }();
  return dtype;
}

const py::dtype& ranges_dtype() {
  static const py::dtype& dtype = []() -> const py::dtype& {
    const io::RangeRecord r{};
    return record_dtype(py::make_tuple("t", "antenna", "tag_id", "range_m", "range_sigma_m"),
                        py::make_tuple("<f8", "<i4", "<u8", "<f8", "<f8"),
                        py::make_tuple(offset(r, &r.t), offset(r, &r.antenna), offset(r, &r.tag_id),
                                       offset(r, &r.range_m), offset(r, &r.sigma_m)),
                        sizeof(io::RangeRecord));
  }();
  return dtype;
}

const py::dtype& odometry_dtype() {
  static const py::dtype& dtype = []() -> const py::dtype& {
    const io::OdometryRecord r{};
    return record_dtype(
        py::make_tuple("t", "speed_mps", "yaw_rate_rad_s"), py::make_tuple("<f8", "<f8", "<f8"),
        py::make_tuple(offset(r, &r.t), offset(r, &r.speed_mps), offset(r, &r.yaw_rate_rad_s)),
        sizeof(io::OdometryRecord));
  }();
  return dtype;
}

// A read-only array over `records`, keeping the snapshot that owns them alive.
template <class Record>
py::array view(const std::shared_ptr<const io::Dataset>& owner, const std::vector<Record>& records,
               const py::dtype& dtype) {
  if (records.empty()) return py::array(dtype, std::vector<py::ssize_t>{0});
  auto* keep = new std::shared_ptr<const io::Dataset>(owner);
  const py::capsule base(keep, [](void* pointer) {
    delete static_cast<std::shared_ptr<const io::Dataset>*>(pointer);
  });
  py::array array(dtype, std::vector<py::ssize_t>{static_cast<py::ssize_t>(records.size())},
                  std::vector<py::ssize_t>{static_cast<py::ssize_t>(sizeof(Record))},
                  records.data(), base);
  array.attr("setflags")(py::arg("write") = false);
  return array;
}

// Copy on write: `change` edits a copy, which becomes the dataset's snapshot.
template <class Change>
void modify(SharedDataset& shared, Change&& change) {
  auto next = std::make_shared<io::Dataset>(*shared.data);
  change(*next);
  shared.data = std::move(next);
}

std::vector<io::RfidRecord> rfid_from(const py::object& o) {
  const std::string source = "rfid";
  const std::size_t n = column_size(o, "t", source);
  const auto t = column<double>(o, "t", source, n);
  const auto antenna = column<std::int64_t>(o, "antenna", source, n);
  const auto tag = column<std::uint64_t>(o, "tag_id", source, n);
  const auto rssi = column<double>(o, "rssi", source, n);
  std::vector<io::RfidRecord> records(n);
  for (std::size_t i = 0; i < n; ++i) {
    records[i] = {t.data()[i], static_cast<int>(antenna.data()[i]), tag.data()[i], rssi.data()[i]};
  }
  return records;
}

std::vector<io::ImuRecord> imu_from(const py::object& o) {
  const std::string source = "imu";
  const std::size_t n = column_size(o, "t", source);
  const auto t = column<double>(o, "t", source, n);
  const char* names[] = {"ax", "ay", "az", "gx", "gy", "gz"};
  std::vector<py::array_t<double, py::array::c_style | py::array::forcecast>> c;
  for (const char* name : names) c.push_back(column<double>(o, name, source, n));
  std::vector<io::ImuRecord> records(n);
  for (std::size_t i = 0; i < n; ++i) {
    records[i].t = t.data()[i];
    records[i].accel = {c[0].data()[i], c[1].data()[i], c[2].data()[i]};
    records[i].gyro = {c[3].data()[i], c[4].data()[i], c[5].data()[i]};
  }
  return records;
}

template <class Record>
std::vector<Record> scalar_records_from(const py::object& o, const char* source,
                                        const char* value_name, double Record::*value) {
  const std::size_t n = column_size(o, "t", source);
  const auto t = column<double>(o, "t", source, n);
  const auto v = column<double>(o, value_name, source, n);
  std::vector<Record> records(n);
  for (std::size_t i = 0; i < n; ++i) {
    records[i].t = t.data()[i];
    records[i].*value = v.data()[i];
  }
  return records;
}

/// Ground truth assigned from Python, with which of yaw / speed were derived.
struct GroundTruthFrom {
  std::vector<io::GroundTruthRecord> records;
  bool yaw_derived = false;
  bool speed_derived = false;
};

// t, x, y, z required; yaw, speed and lane optional as in a version-2 groundtruth.csv: a
// missing yaw / speed column is derived from the positions (io/groundtruth.hpp) and left out
// again by write(); a missing lane is -1 (unknown).
GroundTruthFrom groundtruth_from(const py::object& o) {
  using Column = py::array_t<double, py::array::c_style | py::array::forcecast>;
  const std::string source = "groundtruth";
  const std::size_t n = column_size(o, "t", source);
  const auto t = column<double>(o, "t", source, n);
  const auto x = column<double>(o, "x", source, n);
  const auto y = column<double>(o, "y", source, n);
  const auto z = column<double>(o, "z", source, n);
  std::optional<Column> yaw, speed;
  if (has_column(o, "yaw")) yaw = column<double>(o, "yaw", source, n);
  if (has_column(o, "speed")) speed = column<double>(o, "speed", source, n);
  std::optional<py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>> lane;
  if (has_column(o, "lane")) lane = column<std::int64_t>(o, "lane", source, n);
  GroundTruthFrom out;
  out.yaw_derived = !yaw;
  out.speed_derived = !speed;
  out.records.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    auto& r = out.records[i];
    r.t = t.data()[i];
    r.position = {x.data()[i], y.data()[i], z.data()[i]};
    if (yaw) r.yaw = yaw->data()[i];
    if (speed) r.speed = speed->data()[i];
    r.lane = lane ? static_cast<int>(lane->data()[i]) : -1;
    // The finite differences need the order read_dataset guarantees for a file.
    if ((out.yaw_derived || out.speed_derived) && i > 0 && !(r.t > out.records[i - 1].t))
      throw Error(source, i + 1, "t",
                  "expected strictly increasing time (yaw / speed are derived from the "
                  "positions when their column is absent)");
  }
  if (out.yaw_derived || out.speed_derived)
    io::derive_groundtruth_motion(out.records, out.yaw_derived, out.speed_derived);
  return out;
}

std::vector<io::RangeRecord> ranges_from(const py::object& o) {
  const std::string source = "ranges";
  const std::size_t n = column_size(o, "t", source);
  const auto t = column<double>(o, "t", source, n);
  const auto antenna = column<std::int64_t>(o, "antenna", source, n);
  const auto tag = column<std::uint64_t>(o, "tag_id", source, n);
  const auto range = column<double>(o, "range_m", source, n);
  // range_sigma_m is optional as in ranges.csv: missing, 0 or NaN = not stated.
  std::optional<py::array_t<double, py::array::c_style | py::array::forcecast>> sigma;
  if (has_column(o, "range_sigma_m")) sigma = column<double>(o, "range_sigma_m", source, n);
  std::vector<io::RangeRecord> records(n);
  for (std::size_t i = 0; i < n; ++i) {
    auto& r = records[i];
    r.t = t.data()[i];
    r.antenna = static_cast<int>(antenna.data()[i]);
    r.tag_id = tag.data()[i];
    r.range_m = range.data()[i];
    if (sigma && !std::isnan(sigma->data()[i])) r.sigma_m = sigma->data()[i];
  }
  return records;
}

std::vector<io::OdometryRecord> odometry_from(const py::object& o) {
  const std::string source = "odometry";
  const std::size_t n = column_size(o, "t", source);
  const auto t = column<double>(o, "t", source, n);
  const auto speed = column<double>(o, "speed_mps", source, n);
  const auto yaw_rate = column<double>(o, "yaw_rate_rad_s", source, n);
  std::vector<io::OdometryRecord> records(n);
  for (std::size_t i = 0; i < n; ++i)
    records[i] = {t.data()[i], speed.data()[i], yaw_rate.data()[i]};
  return records;
}

/// One row of the gnss array: gnss.csv's ENU columns, NaN where the fix has no value (z and
/// sigma_v_m of a 2-D fix, speed_mps, course_rad).
struct GnssRow {
  double t, x, y, z, sigma_h_m, sigma_v_m, speed_mps, course_rad;
};

// A copy, not a view: GnssRecord holds std::optional members, which numpy cannot describe.
py::array gnss_to_array(const std::vector<io::GnssRecord>& gnss) {
  py::array_t<GnssRow> array(static_cast<py::ssize_t>(gnss.size()));
  GnssRow* rows = array.mutable_data();
  for (std::size_t i = 0; i < gnss.size(); ++i) {
    const io::GnssRecord& r = gnss[i];
    const bool height = r.sigma_v_m != 0.0;  // records.hpp: sigma_v_m 0 = no usable height
    rows[i] = {r.t,
               r.position.x(),
               r.position.y(),
               height ? r.position.z() : kNaN,
               r.sigma_h_m,
               height ? r.sigma_v_m : kNaN,
               r.speed_mps.value_or(kNaN),
               r.course_rad.value_or(kNaN)};
  }
  array.attr("setflags")(py::arg("write") = false);  // like the views: assign to change
  return array;
}

// t, x, y, sigma_h_m required; z with sigma_v_m, speed_mps, course_rad optional (a missing
// column or NaN = no value, as an empty cell of gnss.csv). A height needs its sigma and a sigma
// its height, as the reader demands.
std::vector<io::GnssRecord> gnss_from(const py::object& o) {
  using Column = py::array_t<double, py::array::c_style | py::array::forcecast>;
  const std::string source = "gnss";
  const std::size_t n = column_size(o, "t", source);
  const auto t = column<double>(o, "t", source, n);
  const auto x = column<double>(o, "x", source, n);
  const auto y = column<double>(o, "y", source, n);
  const auto sigma_h = column<double>(o, "sigma_h_m", source, n);
  auto optional_column = [&](const char* name) -> std::optional<Column> {
    if (!has_column(o, name)) return std::nullopt;
    return column<double>(o, name, source, n);
  };
  const auto z = optional_column("z");
  const auto sigma_v = optional_column("sigma_v_m");
  const auto speed = optional_column("speed_mps");
  const auto course = optional_column("course_rad");
  auto value = [](const std::optional<Column>& c, std::size_t i) -> std::optional<double> {
    if (!c || std::isnan(c->data()[i])) return std::nullopt;
    return c->data()[i];
  };
  std::vector<io::GnssRecord> records(n);
  for (std::size_t i = 0; i < n; ++i) {
    auto& r = records[i];
    r.t = t.data()[i];
    r.sigma_h_m = sigma_h.data()[i];
    const auto height = value(z, i);
    auto sigma = value(sigma_v, i);
    if (sigma && *sigma == 0.0) sigma.reset();  // the record's own "no height"
    if (height.has_value() != sigma.has_value())
      throw Error(source, i + 1, height ? "sigma_v_m" : "z",
                  "missing value: a height needs its 1-sigma (expected z and sigma_v_m > 0 "
                  "both, or neither, i.e. NaN, for a 2-D fix)");
    r.position = {x.data()[i], y.data()[i], height.value_or(0.0)};
    r.sigma_v_m = sigma.value_or(0.0);
    r.speed_mps = value(speed, i);
    r.course_rad = value(course, i);
  }
  return records;
}

py::array tags_to_array(const site::TagDatabase& tags) {
  py::array_t<TagRow> array(static_cast<py::ssize_t>(tags.size()));
  TagRow* rows = array.mutable_data();
  for (std::size_t i = 0; i < tags.size(); ++i) {
    const site::Tag& tag = tags.tags()[i];
    rows[i] = {tag.id,
               tag.position_enu.x(),
               tag.position_enu.y(),
               tag.position_enu.z(),
               tag.r1.value_or(kNaN),
               tag.tx_interval_s.value_or(kNaN),
               tag.boundary};
  }
  return array;
}

site::TagDatabase tags_from(const py::object& o) {
  const std::string source = "tags";
  const std::size_t n = column_size(o, "tag_id", source);
  const auto id = column<std::uint64_t>(o, "tag_id", source, n);
  const auto x = column<double>(o, "x", source, n);
  const auto y = column<double>(o, "y", source, n);
  const auto z = column<double>(o, "z", source, n);
  std::vector<py::array_t<double, py::array::c_style | py::array::forcecast>> optional;
  auto get = [&](const char* name) -> const double* {
    if (!has_column(o, name)) return nullptr;
    optional.push_back(column<double>(o, name, source, n));
    return optional.back().data();
  };
  const double* r1 = get("r1");
  const double* tx = get("tx_interval_s");
  std::optional<py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>> boundary;
  if (has_column(o, "boundary")) boundary = column<std::int64_t>(o, "boundary", source, n);
  std::vector<site::Tag> tags(n);
  for (std::size_t i = 0; i < n; ++i) {
    auto& tag = tags[i];
    tag.id = id.data()[i];
    tag.position_enu = {x.data()[i], y.data()[i], z.data()[i]};
    if (r1 != nullptr && !std::isnan(r1[i])) tag.r1 = r1[i];
    if (tx != nullptr && !std::isnan(tx[i])) tag.tx_interval_s = tx[i];
    if (boundary) tag.boundary = static_cast<int>(boundary->data()[i]);
  }
  return site::TagDatabase(std::move(tags));
}

py::array vectors_to_array(const std::vector<Eigen::Vector3d>& points) {
  py::array_t<double> array({static_cast<py::ssize_t>(points.size()), py::ssize_t{3}});
  auto out = array.mutable_unchecked<2>();
  for (std::size_t i = 0; i < points.size(); ++i)
    for (int k = 0; k < 3; ++k) out(static_cast<py::ssize_t>(i), k) = points[i][k];
  return array;
}

std::vector<Eigen::Vector3d> vectors_from(const py::handle& h, const std::string& field) {
  const auto array = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(h);
  if (!array || array.ndim() != 2 || array.shape(1) != 3)
    throw Error("meta", 0, field, "expected an (n, 3) array of numbers");
  std::vector<Eigen::Vector3d> points(static_cast<std::size_t>(array.shape(0)));
  const auto in = array.unchecked<2>();
  for (std::size_t i = 0; i < points.size(); ++i)
    points[i] = {in(static_cast<py::ssize_t>(i), 0), in(static_cast<py::ssize_t>(i), 1),
                 in(static_cast<py::ssize_t>(i), 2)};
  return points;
}

py::dict sensor_to_dict(const io::SensorInfo& s) {
  py::dict d;
  d["present"] = s.present;
  d["rate_hz"] = s.rate_hz;
  d["noise_sigma"] = s.noise_sigma;
  return d;
}

py::dict meta_to_dict(const io::DatasetMeta& meta) {
  py::dict d;
  d["format_version"] = meta.format_version;
  if (meta.origin) {
    py::dict origin;
    origin["latitude_deg"] = meta.origin->latitude_deg;
    origin["longitude_deg"] = meta.origin->longitude_deg;
    origin["height_m"] = meta.origin->height_m;
    d["origin"] = origin;
  } else {
    d["origin"] = py::none();
  }
  d["rssi_unit"] = meta.rssi_unit == io::RssiUnit::kDbm ? "dbm" : "normalised-255";
  d["rssi_min"] = meta.rssi_min;
  d["rssi_max"] = meta.rssi_max;
  d["antennas"] = vectors_to_array(meta.antennas);
  d["imu_lever_arm"] = py::array_t<double>(3, meta.imu_lever_arm.data());
  py::dict sensors;
  sensors["imu"] = sensor_to_dict(meta.imu);
  sensors["wheel"] = sensor_to_dict(meta.wheel);
  sensors["compass"] = sensor_to_dict(meta.compass);
  sensors["rfid"] = sensor_to_dict(meta.rfid);
  sensors["ranges"] = sensor_to_dict(meta.ranges);
  sensors["gnss"] = sensor_to_dict(meta.gnss);
  sensors["odometry"] = sensor_to_dict(meta.odometry);
  d["sensors"] = sensors;
  if (meta.road) {
    py::dict road;
    road["centreline"] = vectors_to_array(meta.road->centreline);
    road["lane_widths_m"] = meta.road->lane_widths_m;
    road["height_m"] = meta.road->height_m;
    d["road"] = road;
  } else {
    d["road"] = py::none();
  }
  d["provenance"] = meta.provenance;
  return d;
}

// Reads `key` of `d` into `value` when present (a missing key keeps the default).
template <class T>
void read_key(const py::dict& d, const char* key, T& value, const std::string& prefix = "") {
  if (!d.contains(key)) return;
  try {
    value = d[key].cast<T>();
  } catch (const py::cast_error&) {
    throw Error("meta", 0, prefix + key, "has the wrong type");
  }
}

io::DatasetMeta meta_from_dict(const py::dict& d) {
  static const char* const kKeys[] = {"format_version", "origin",    "rssi_unit",     "rssi_min",
                                      "rssi_max",       "antennas",  "imu_lever_arm", "sensors",
                                      "road",           "provenance"};
  for (const auto& item : d) {
    const std::string key = py::str(item.first);
    bool known = false;
    for (const char* k : kKeys) known = known || key == k;
    if (!known) throw Error("meta", 0, key, "unknown key");
  }
  io::DatasetMeta meta;
  read_key(d, "format_version", meta.format_version);
  if (d.contains("origin") && !d["origin"].is_none()) {
    const auto origin = d["origin"].cast<py::dict>();
    io::GeodeticOrigin o;
    read_key(origin, "latitude_deg", o.latitude_deg, "origin.");
    read_key(origin, "longitude_deg", o.longitude_deg, "origin.");
    read_key(origin, "height_m", o.height_m, "origin.");
    meta.origin = o;
  }
  std::string unit = "dbm";
  read_key(d, "rssi_unit", unit);
  if (unit == "dbm") {
    meta.rssi_unit = io::RssiUnit::kDbm;
  } else if (unit == "normalised-255") {
    meta.rssi_unit = io::RssiUnit::kNormalised255;
  } else {
    throw Error("meta", 0, "rssi_unit", "expected 'dbm' or 'normalised-255', got '" + unit + "'");
  }
  read_key(d, "rssi_min", meta.rssi_min);
  read_key(d, "rssi_max", meta.rssi_max);
  if (d.contains("antennas")) meta.antennas = vectors_from(d["antennas"], "antennas");
  if (d.contains("imu_lever_arm")) {
    const auto arm = vectors_from(
        py::module_::import("numpy").attr("reshape")(d["imu_lever_arm"], py::make_tuple(1, 3)),
        "imu_lever_arm");
    meta.imu_lever_arm = arm.front();
  }
  if (d.contains("sensors")) {
    const auto sensors = d["sensors"].cast<py::dict>();
    auto sensor = [&](const char* name, io::SensorInfo& info) {
      if (!sensors.contains(name)) return;
      const auto s = sensors[name].cast<py::dict>();
      const std::string prefix = std::string("sensors.") + name + ".";
      read_key(s, "present", info.present, prefix);
      read_key(s, "rate_hz", info.rate_hz, prefix);
      read_key(s, "noise_sigma", info.noise_sigma, prefix);
    };
    sensor("imu", meta.imu);
    sensor("wheel", meta.wheel);
    sensor("compass", meta.compass);
    sensor("rfid", meta.rfid);
    sensor("ranges", meta.ranges);
    sensor("gnss", meta.gnss);
    sensor("odometry", meta.odometry);
  }
  if (d.contains("road") && !d["road"].is_none()) {
    const auto road = d["road"].cast<py::dict>();
    geo::RoadSpec spec;
    if (road.contains("centreline"))
      spec.centreline = vectors_from(road["centreline"], "road.centreline");
    read_key(road, "lane_widths_m", spec.lane_widths_m, "road.");
    read_key(road, "height_m", spec.height_m, "road.");
    meta.road = spec;
  }
  read_key(d, "provenance", meta.provenance);
  return meta;
}

// "N ranges, N gnss, N odometry, " for the version-2 record sets that have rows (a version-1
// dataset prints as before).
std::string v2_counts(const io::Dataset& d) {
  std::string text;
  if (!d.ranges.empty()) text += std::to_string(d.ranges.size()) + " ranges, ";
  if (!d.gnss.empty()) text += std::to_string(d.gnss.size()) + " gnss, ";
  if (!d.odometry.empty()) text += std::to_string(d.odometry.size()) + " odometry, ";
  return text;
}

}  // namespace

void bind_dataset(py::module_& m) {
  PYBIND11_NUMPY_DTYPE(TagRow, tag_id, x, y, z, r1, tx_interval_s, boundary);
  PYBIND11_NUMPY_DTYPE(GnssRow, t, x, y, z, sigma_h_m, sigma_v_m, speed_mps, course_rad);

  py::class_<SharedDataset>(m, "Dataset", R"doc(
A dataset (docs/dataset-format.md, format v1 or v2) in memory.

Records are read-only numpy structured arrays viewing the C++ data without a copy
(fields as in the CSV files): rfid (t, antenna, tag_id, rssi), imu (t, ax, ay, az, gx,
gy, gz), wheel (t, speed), compass (t, yaw), groundtruth (t, x, y, z, yaw, speed, lane),
ranges (t, antenna, tag_id, range_m, range_sigma_m; 0 = sigma not stated), odometry
(t, speed_mps, yaw_rate_rad_s). gnss is a read-only copy (t, x, y, z, sigma_h_m,
sigma_v_m, speed_mps, course_rad; ENU metres, NaN where the fix has no value: z and
sigma_v_m of a 2-D fix, speed_mps, course_rad).
Assigning a record attribute (a structured array, a dict of arrays or a DataFrame with
those columns; optional columns as in the CSV files) replaces that record set; views
handed out before stay valid. A groundtruth without yaw / speed gets them derived from
the positions (docs/dataset-format.md "Position only"), and write() leaves them out.
tags is a structured array (tag_id, x, y, z, r1, tx_interval_s, boundary; NaN = not
given), meta a dict of dataset.yaml's contents.)doc")
      .def(py::init<>(), "An empty dataset (no tags, no records, default meta).")
      .def_static(
          "read",
          [](const std::filesystem::path& directory) {
            SharedDataset shared;
            {
              py::gil_scoped_release release;
              shared.data = std::make_shared<io::Dataset>(io::read_dataset(directory.string()));
            }
            return shared;
          },
          py::arg("directory"), "Reads a dataset directory (as `tagnav validate` checks it).")
      .def(
          "write",
          [](const SharedDataset& self, const std::filesystem::path& directory) {
            const auto data = self.data;
            py::gil_scoped_release release;
            io::write_dataset(*data, directory.string());
          },
          py::arg("directory"), "Writes the dataset directory (byte-identical to the CLI's).")
      .def("copy", [](const SharedDataset& self) { return SharedDataset{self.data}; })
      .def_property(
          "rfid", [](const SharedDataset& s) { return view(s.data, s.data->rfid, rfid_dtype()); },
          [](SharedDataset& s, const py::object& o) {
            auto records = rfid_from(o);
            modify(s, [&](io::Dataset& d) { d.rfid = std::move(records); });
          })
      .def_property(
          "imu", [](const SharedDataset& s) { return view(s.data, s.data->imu, imu_dtype()); },
          [](SharedDataset& s, const py::object& o) {
            auto records = imu_from(o);
            modify(s, [&](io::Dataset& d) { d.imu = std::move(records); });
          })
      .def_property(
          "wheel",
          [](const SharedDataset& s) { return view(s.data, s.data->wheel, wheel_dtype()); },
          [](SharedDataset& s, const py::object& o) {
            auto records = scalar_records_from(o, "wheel", "speed", &io::WheelRecord::speed);
            modify(s, [&](io::Dataset& d) { d.wheel = std::move(records); });
          })
      .def_property(
          "compass",
          [](const SharedDataset& s) { return view(s.data, s.data->compass, compass_dtype()); },
          [](SharedDataset& s, const py::object& o) {
            auto records = scalar_records_from(o, "compass", "yaw", &io::CompassRecord::yaw);
            modify(s, [&](io::Dataset& d) { d.compass = std::move(records); });
          })
      .def_property(
          "groundtruth",
          [](const SharedDataset& s) {
            return view(s.data, s.data->groundtruth, groundtruth_dtype());
          },
          [](SharedDataset& s, const py::object& o) {
            auto truth = groundtruth_from(o);
            modify(s, [&](io::Dataset& d) {
              d.groundtruth = std::move(truth.records);
              d.groundtruth_yaw_derived = truth.yaw_derived;
              d.groundtruth_speed_derived = truth.speed_derived;
            });
          })
      .def_property(
          "ranges",
          [](const SharedDataset& s) { return view(s.data, s.data->ranges, ranges_dtype()); },
          [](SharedDataset& s, const py::object& o) {
            auto records = ranges_from(o);
            modify(s, [&](io::Dataset& d) { d.ranges = std::move(records); });
          })
      .def_property(
          "gnss", [](const SharedDataset& s) { return gnss_to_array(s.data->gnss); },
          [](SharedDataset& s, const py::object& o) {
            auto records = gnss_from(o);
            modify(s, [&](io::Dataset& d) { d.gnss = std::move(records); });
          })
      .def_property(
          "odometry",
          [](const SharedDataset& s) { return view(s.data, s.data->odometry, odometry_dtype()); },
          [](SharedDataset& s, const py::object& o) {
            auto records = odometry_from(o);
            modify(s, [&](io::Dataset& d) { d.odometry = std::move(records); });
          })
      .def_property(
          "tags", [](const SharedDataset& s) { return tags_to_array(s.data->tags); },
          [](SharedDataset& s, const py::object& o) {
            auto tags = tags_from(o);
            modify(s, [&](io::Dataset& d) { d.tags = std::move(tags); });
          })
      .def_property(
          "meta", [](const SharedDataset& s) { return meta_to_dict(s.data->meta); },
          [](SharedDataset& s, const py::dict& d) {
            auto meta = meta_from_dict(d);
            modify(s, [&](io::Dataset& data) { data.meta = std::move(meta); });
          })
      .def("__repr__", [](const SharedDataset& s) {
        const io::Dataset& d = *s.data;
        return "<tagnav.Dataset: " + std::to_string(d.tags.size()) + " tags, " +
               std::to_string(d.rfid.size()) + " rfid, " + std::to_string(d.imu.size()) + " imu, " +
               std::to_string(d.wheel.size()) + " wheel, " + std::to_string(d.compass.size()) +
               " compass, " + v2_counts(d) + std::to_string(d.groundtruth.size()) +
               " groundtruth rows>";
      });
}

}  // namespace tagnav::python
