// write_dataset: deterministic text (fixed column order, shortest round-trip doubles), so the
// simulator's "same seed -> byte-identical dataset" holds and files diff cleanly.

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "dataset_yaml.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/io/dataset_io.hpp"
#include "text_format.hpp"

namespace tagnav::io {

namespace {

constexpr std::size_t kFlushBytes = std::size_t{1} << 20;  // bounded memory for large files

// Buffered CSV output; numbers checked finite so that every written file reads back.
class CsvWriter {
 public:
  CsvWriter(std::string path, std::string_view header) : path_(std::move(path)) {
    file_ = std::fopen(path_.c_str(), "wb");
    if (file_ == nullptr) {
      throw Error(path_, 0, "", std::string("cannot write: ") + std::strerror(errno));
    }
    buffer_.reserve(kFlushBytes + 4096);
    buffer_ += header;
    buffer_ += '\n';
    line_ = 1;
  }
  ~CsvWriter() {
    if (file_ != nullptr) std::fclose(file_);
  }
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  CsvWriter& number(double value, std::string_view column) {
    separator();
    if (!std::isfinite(value)) {
      throw Error(path_, line_ + 1, std::string(column),
                  "cannot write a non-finite value (" + detail::format_double(value) + ")");
    }
    detail::append_double(buffer_, value);
    return *this;
  }
  CsvWriter& integer(std::int64_t value) {
    separator();
    detail::append_int(buffer_, value);
    return *this;
  }
  CsvWriter& id(std::uint64_t value) {
    separator();
    detail::append_uint(buffer_, value);
    return *this;
  }
  CsvWriter& empty() {
    separator();
    return *this;
  }
  void end_row() {
    buffer_ += '\n';
    ++line_;
    first_in_row_ = true;
    if (buffer_.size() >= kFlushBytes) flush();
  }
  void close() {
    flush();
    const int status = std::fclose(file_);
    file_ = nullptr;
    if (status != 0)
      throw Error(path_, 0, "", std::string("cannot write: ") + std::strerror(errno));
  }

 private:
  void separator() {
    if (!first_in_row_) buffer_ += ',';
    first_in_row_ = false;
  }
  void flush() {
    if (!buffer_.empty() &&
        std::fwrite(buffer_.data(), 1, buffer_.size(), file_) != buffer_.size()) {
      throw Error(path_, 0, "", std::string("cannot write: ") + std::strerror(errno));
    }
    buffer_.clear();
  }

  std::string path_;
  std::FILE* file_ = nullptr;
  std::string buffer_;
  std::size_t line_ = 0;
  bool first_in_row_ = true;
};

std::string path_in(const std::string& directory, std::string_view name) {
  return (std::filesystem::path(directory) / name).string();
}

void write_text(const std::string& path, const std::string& text) {
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr)
    throw Error(path, 0, "", std::string("cannot write: ") + std::strerror(errno));
  const bool ok = std::fwrite(text.data(), 1, text.size(), file) == text.size();
  if (std::fclose(file) != 0 || !ok) {
    throw Error(path, 0, "", std::string("cannot write: ") + std::strerror(errno));
  }
}

void write_tags(const site::TagDatabase& tags, const std::string& path) {
  bool any_r1 = false, any_tx = false, any_boundary = false;
  for (const auto& tag : tags.tags()) {
    any_r1 = any_r1 || tag.r1.has_value();
    any_tx = any_tx || tag.tx_interval_s.has_value();
    any_boundary = any_boundary || tag.boundary != -1;
  }
  std::string header = "tag_id,x,y,z";
  if (any_r1) header += ",r1";
  if (any_tx) header += ",tx_interval";
  if (any_boundary) header += ",boundary";
  CsvWriter out(path, header);
  for (const auto& tag : tags.tags()) {
    out.id(tag.id)
        .number(tag.position_enu.x(), "x")
        .number(tag.position_enu.y(), "y")
        .number(tag.position_enu.z(), "z");
    if (any_r1) tag.r1 ? out.number(*tag.r1, "r1") : out.empty();
    if (any_tx) tag.tx_interval_s ? out.number(*tag.tx_interval_s, "tx_interval") : out.empty();
    if (any_boundary) out.integer(tag.boundary);
    out.end_row();
  }
  out.close();
}

// ranges.csv: range_sigma_m only when some range states one (0 = not stated -> empty).
void write_ranges(const std::vector<RangeRecord>& ranges, const std::string& path) {
  bool any_sigma = false;
  for (const auto& r : ranges) any_sigma = any_sigma || r.sigma_m != 0.0;
  CsvWriter out(path,
                any_sigma ? "t,antenna,tag_id,range_m,range_sigma_m" : "t,antenna,tag_id,range_m");
  for (const auto& r : ranges) {
    out.number(r.t, "t").integer(r.antenna).id(r.tag_id).number(r.range_m, "range_m");
    if (any_sigma) r.sigma_m != 0.0 ? out.number(r.sigma_m, "range_sigma_m") : out.empty();
    out.end_row();
  }
  out.close();
}

// gnss.csv in ENU: the optional columns only when some fix has a value; a 2-D fix
// (sigma_v_m = 0) leaves z and sigma_v_m empty.
void write_gnss(const std::vector<GnssRecord>& gnss, const std::string& path) {
  bool any_height = false, any_speed = false, any_course = false;
  for (const auto& r : gnss) {
    any_height = any_height || r.sigma_v_m != 0.0;
    any_speed = any_speed || r.speed_mps.has_value();
    any_course = any_course || r.course_rad.has_value();
  }
  std::string header = any_height ? "t,x,y,z,sigma_h_m,sigma_v_m" : "t,x,y,sigma_h_m";
  if (any_speed) header += ",speed_mps";
  if (any_course) header += ",course_rad";
  CsvWriter out(path, header);
  for (const auto& r : gnss) {
    const bool height = r.sigma_v_m != 0.0;
    out.number(r.t, "t").number(r.position.x(), "x").number(r.position.y(), "y");
    if (any_height) height ? out.number(r.position.z(), "z") : out.empty();
    out.number(r.sigma_h_m, "sigma_h_m");
    if (any_height) height ? out.number(r.sigma_v_m, "sigma_v_m") : out.empty();
    if (any_speed) r.speed_mps ? out.number(*r.speed_mps, "speed_mps") : out.empty();
    if (any_course) r.course_rad ? out.number(*r.course_rad, "course_rad") : out.empty();
    out.end_row();
  }
  out.close();
}

// The lowest format version that holds the dataset, so that a dataset without the version-2
// sensors is written exactly as before version 2 existed (docs/dataset-format.md).
int needed_format_version(const Dataset& dataset, const DatasetMeta& meta) {
  const bool v2 = meta.ranges.present || meta.gnss.present || meta.odometry.present ||
                  dataset.groundtruth_yaw_derived || dataset.groundtruth_speed_derived;
  return v2 ? 2 : 1;
}

}  // namespace

void write_dataset(const Dataset& dataset, const std::string& directory) {
  std::error_code ec;
  std::filesystem::create_directories(directory, ec);
  if (ec) throw Error(directory, 0, "", "cannot create directory: " + ec.message());

  // A sensor with records is present whatever its flag says, so nothing given is dropped.
  DatasetMeta meta = dataset.meta;
  meta.imu.present = meta.imu.present || !dataset.imu.empty();
  meta.wheel.present = meta.wheel.present || !dataset.wheel.empty();
  meta.compass.present = meta.compass.present || !dataset.compass.empty();
  meta.rfid.present = meta.rfid.present || !dataset.rfid.empty();
  meta.ranges.present = meta.ranges.present || !dataset.ranges.empty();
  meta.gnss.present = meta.gnss.present || !dataset.gnss.empty();
  meta.odometry.present = meta.odometry.present || !dataset.odometry.empty();

  const std::string yaml_path = path_in(directory, "dataset.yaml");
  write_text(yaml_path, detail::write_meta(meta, needed_format_version(dataset, meta), yaml_path));

  if (!dataset.tags.empty()) write_tags(dataset.tags, path_in(directory, "tags.csv"));

  if (meta.rfid.present) {
    CsvWriter out(path_in(directory, "rfid.csv"), "t,antenna,tag_id,rssi");
    for (const auto& r : dataset.rfid) {
      out.number(r.t, "t").integer(r.antenna).id(r.tag_id).number(r.rssi, "rssi").end_row();
    }
    out.close();
  }
  if (meta.imu.present) {
    CsvWriter out(path_in(directory, "imu.csv"), "t,ax,ay,az,gx,gy,gz");
    for (const auto& r : dataset.imu) {
      out.number(r.t, "t")
          .number(r.accel.x(), "ax")
          .number(r.accel.y(), "ay")
          .number(r.accel.z(), "az")
          .number(r.gyro.x(), "gx")
          .number(r.gyro.y(), "gy")
          .number(r.gyro.z(), "gz")
          .end_row();
    }
    out.close();
  }
  if (meta.wheel.present) {
    CsvWriter out(path_in(directory, "wheel.csv"), "t,speed");
    for (const auto& r : dataset.wheel) out.number(r.t, "t").number(r.speed, "speed").end_row();
    out.close();
  }
  if (meta.compass.present) {
    CsvWriter out(path_in(directory, "compass.csv"), "t,yaw");
    for (const auto& r : dataset.compass) out.number(r.t, "t").number(r.yaw, "yaw").end_row();
    out.close();
  }
  if (meta.ranges.present) write_ranges(dataset.ranges, path_in(directory, "ranges.csv"));
  if (meta.gnss.present) write_gnss(dataset.gnss, path_in(directory, "gnss.csv"));
  if (meta.odometry.present) {
    CsvWriter out(path_in(directory, "odometry.csv"), "t,speed_mps,yaw_rate_rad_s");
    for (const auto& r : dataset.odometry) {
      out.number(r.t, "t")
          .number(r.speed_mps, "speed_mps")
          .number(r.yaw_rate_rad_s, "yaw_rate_rad_s")
          .end_row();
    }
    out.close();
  }
  if (!dataset.groundtruth.empty()) {
    // A column derived from the positions on read is left out again (write -> read gives
    // the same values back).
    const bool yaw = !dataset.groundtruth_yaw_derived;
    const bool speed = !dataset.groundtruth_speed_derived;
    std::string header = "t,x,y,z";
    if (yaw) header += ",yaw";
    if (speed) header += ",speed";
    header += ",lane";
    CsvWriter out(path_in(directory, "groundtruth.csv"), header);
    for (const auto& r : dataset.groundtruth) {
      out.number(r.t, "t")
          .number(r.position.x(), "x")
          .number(r.position.y(), "y")
          .number(r.position.z(), "z");
      if (yaw) out.number(r.yaw, "yaw");
      if (speed) out.number(r.speed, "speed");
      out.integer(r.lane).end_row();
    }
    out.close();
  }
}

}  // namespace tagnav::io
