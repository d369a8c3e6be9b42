// read_dataset / validate_dataset: dataset.yaml first (it declares the RSSI range, antennas,
// origin and road the CSV checks need), then tags.csv (rfid.csv checks tag ids against it),
// then the sensor files. Every file is read in one go and parsed in place (csv_reader.hpp).

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <exception>
#include <filesystem>
#include <future>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <thread>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "csv_reader.hpp"
#include "dataset_yaml.hpp"
#include "issue_log.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/core/huge_pages.hpp"
#include "tagnav/geo/local_frame.hpp"
#include "tagnav/io/dataset_io.hpp"
#include "tagnav/io/dataset_reading.hpp"
#include "tagnav/io/dataset_summary.hpp"
#include "tagnav/io/event_stream.hpp"
#include "tagnav/io/geodetic.hpp"
#include "tagnav/io/groundtruth.hpp"
#include "tagnav/io/plausibility.hpp"
#include "tagnav/io/record_feed.hpp"
#include "text_format.hpp"

namespace tagnav::io {

namespace {

using detail::ColumnSpec;
using detail::CsvReader;
using detail::format_double;
using detail::IssueLog;
using detail::NumberStatus;
using detail::quote;

constexpr std::size_t kMaxYamlBytes = std::size_t{16} << 20;  // far above any road description
constexpr std::int64_t kMaxBoundaryIndex = 1000;              // lanes + 1 of any real road
constexpr std::int64_t kMaxLaneIndex = 1000;

/// A whole file in memory: memory-mapped (MAP_POPULATE maps all pages in one call, no copy
/// and no per-page faults, which dominated reading a 100 MB file), or read into a heap buffer
/// when mapping is not possible.
class FileBuffer {
 public:
  FileBuffer() = default;
  ~FileBuffer() {
    if (map_ != nullptr) ::munmap(map_, size_);
  }
  FileBuffer(const FileBuffer&) = delete;
  FileBuffer& operator=(const FileBuffer&) = delete;

  [[nodiscard]] std::string_view view() const {
    return {map_ != nullptr ? static_cast<const char*>(map_) : heap_.get(), size_};
  }
  [[nodiscard]] std::size_t size() const noexcept { return size_; }

  /// Gives the bytes back (unmapped or freed); view() is empty afterwards.
  void release() noexcept {
    if (map_ != nullptr) ::munmap(map_, size_);
    map_ = nullptr;
    heap_.reset();
    size_ = 0;
  }

  /// Reads an open regular file of `size` bytes; false with errno set on failure.
  bool load(int fd, std::size_t size) {
    size_ = size;
    if (size == 0) return true;
    void* map = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
    if (map != MAP_FAILED) {
      map_ = map;
      ::madvise(map_, size_, MADV_SEQUENTIAL);
      return true;
    }
    heap_ = std::make_unique_for_overwrite<char[]>(size);
    std::size_t done = 0;
    while (done < size) {
      const ssize_t n = ::read(fd, heap_.get() + done, size - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      done += static_cast<std::size_t>(n);
    }
    size_ = done;  // a file that shrank meanwhile is parsed as far as it goes
    return true;
  }

 private:
  void* map_ = nullptr;
  std::unique_ptr<char[]> heap_;
  std::size_t size_ = 0;
};

enum class Load { kAbsent, kLoaded, kFailed };

Load load_file(const std::string& path, FileBuffer& out, IssueLog& log) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT) return Load::kAbsent;
    log.error(path, 0, "", std::string("cannot open: ") + std::strerror(errno));
    return Load::kFailed;
  }
  struct stat info {};
  Load result = Load::kLoaded;
  if (::fstat(fd, &info) != 0) {
    log.error(path, 0, "", std::string("cannot stat: ") + std::strerror(errno));
    result = Load::kFailed;
  } else if (!S_ISREG(info.st_mode)) {
    log.error(path, 0, "", "not a regular file");
    result = Load::kFailed;
  } else if (!out.load(fd, static_cast<std::size_t>(info.st_size))) {
    log.error(path, 0, "", std::string("read error: ") + std::strerror(errno));
    result = Load::kFailed;
  }
  ::close(fd);
  return result;
}

std::string path_in(const std::string& directory, std::string_view name) {
  return (std::filesystem::path(directory) / name).string();
}

// Size of a file in bytes, 0 when it cannot be stat'ed (absent: the reader reports it).
std::uintmax_t file_bytes(const std::string& path) {
  std::error_code error;
  const std::uintmax_t size = std::filesystem::file_size(path, error);
  return error ? 0 : size;
}

// Field conversion of one CSV row with messages naming column and expectation.
class Row {
 public:
  Row(const CsvReader& csv, IssueLog& log) : csv_(csv), log_(log) {}

  void error(std::size_t slot, std::string message) const {
    log_.error(csv_.file(), csv_.line(), csv_.name(slot), std::move(message));
  }

  bool number(std::size_t slot, double& out, double lo, double hi, std::string_view unit,
              std::string_view range_kind = "plausible") const {
    // The row pass converted most fields already (csv_reader.hpp): an in-range value is done
    // here, inline; the rest, including every malformed one, take the strict path that says
    // what is wrong.
    if (const double* read = csv_.number(slot); read != nullptr && *read >= lo && *read <= hi) {
      out = *read;
      return true;
    }
    return checked_number(slot, out, lo, hi, unit, range_kind);
  }

  bool checked_number(std::size_t slot, double& out, double lo, double hi, std::string_view unit,
                      std::string_view range_kind) const {
    const std::string_view text = csv_.field(slot);
    NumberStatus status = NumberStatus::kOk;
    if (const double* read = csv_.number(slot)) {
      out = *read;
    } else {
      status = detail::parse_double(text, out);
    }
    switch (status) {
      case NumberStatus::kOk:
        break;
      case NumberStatus::kEmpty:
        error(slot, "missing value (expected a number)");
        return false;
      case NumberStatus::kBad:
        error(slot, "bad number " + quote(text) + " (expected a decimal number)");
        return false;
      case NumberStatus::kNonFinite:
        error(slot, quote(text) + " is not finite (expected a finite number)");
        return false;
      case NumberStatus::kOutOfRange:
        error(slot,
              quote(text) + " is out of range for a double (nonzero magnitudes 5e-324 to 1.8e308)");
        return false;
    }
    if (out < lo || out > hi) {
      error(slot, format_double(out) + " outside the " + std::string(range_kind) + " range [" +
                      format_double(lo) + ", " + format_double(hi) + "] " + std::string(unit));
      return false;
    }
    return true;
  }

  bool symmetric(std::size_t slot, double& out, double max_abs, std::string_view unit) const {
    return number(slot, out, -max_abs, max_abs, unit);
  }

  /// number() within one of the limits shared with live input (plausibility.hpp).
  bool within(std::size_t slot, double& out, const FieldLimit& limit) const {
    return number(slot, out, limit.lo, limit.hi, limit.unit, limit.kind);
  }

  /// Absent column or empty field -> nullopt (true); otherwise as number().
  bool optional_number(std::size_t slot, std::optional<double>& out, double lo, double hi,
                       std::string_view unit, std::string_view range_kind = "plausible") const {
    out.reset();
    if (!has_value(slot)) return true;
    double value = 0.0;
    if (!number(slot, value, lo, hi, unit, range_kind)) return false;
    out = value;
    return true;
  }

  bool integer(std::size_t slot, std::int64_t& out, std::int64_t lo, std::int64_t hi,
               std::string_view what) const {
    const std::string_view text = csv_.field(slot);
    switch (detail::parse_int(text, out)) {
      case NumberStatus::kOk:
        break;
      case NumberStatus::kEmpty:
        error(slot, "missing value (expected an integer)");
        return false;
      case NumberStatus::kOutOfRange:
        error(slot,
              "integer " + quote(text) + " is out of range (expected " + std::string(what) + ")");
        return false;
      case NumberStatus::kNonFinite:
      case NumberStatus::kBad:
        error(slot, "bad integer " + quote(text) + " (expected " + std::string(what) + ")");
        return false;
    }
    if (out < lo || out > hi) {
      error(slot, std::to_string(out) + " outside [" + std::to_string(lo) + ", " +
                      std::to_string(hi) + "] (" + std::string(what) + ")");
      return false;
    }
    return true;
  }

  /// Column present and the field non-empty.
  [[nodiscard]] bool has_value(std::size_t slot) const {
    return csv_.has(slot) && !csv_.field(slot).empty();
  }

  bool tag_id(std::size_t slot, TagId& out) const {
    const std::string_view text = csv_.field(slot);
    std::uint64_t value = 0;
    switch (detail::parse_uint(text, value)) {
      case NumberStatus::kOk:
        out = value;
        return true;
      case NumberStatus::kEmpty:
        error(slot, "missing value (expected a tag id)");
        return false;
      default:
        error(slot, "bad tag id " + quote(text) + " (expected a non-negative integer)");
        return false;
    }
  }

 private:
  const CsvReader& csv_;
  IssueLog& log_;
};

// Time order within one file: strictly increasing, or non-decreasing for rfid.csv (several
// antennas receive the same packet at the same instant).
class TimeOrder {
 public:
  explicit TimeOrder(bool strict) : strict_(strict) {}
  bool accept(double t, const CsvReader& csv, IssueLog& log) {
    if (has_last_ && (strict_ ? !(t > last_) : t < last_)) {
      log.error(csv.file(), csv.line(), "t",
                "time " + format_double(t) + (strict_ ? " not after " : " before ") +
                    "the previous row's " + format_double(last_) + " (line " +
                    std::to_string(last_line_) + "); expected " +
                    (strict_ ? "strictly increasing" : "non-decreasing") + " time");
      return false;
    }
    has_last_ = true;
    last_ = t;
    last_line_ = csv.line();
    return true;
  }

 private:
  bool strict_;
  bool has_last_ = false;
  double last_ = 0.0;
  std::size_t last_line_ = 0;
};

// Upper bound on the rows, to reserve once. memchr is vectorised in glibc; a std::count loop
// is not at -O2 and took half the parse time of a 100 MB file.
std::size_t count_lines(std::string_view text) {
  std::size_t lines = 1;
  const char* p = text.data();
  const char* const end = p + text.size();
  while (const auto* newline =
             static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)))) {
    ++lines;
    p = newline + 1;
  }
  return lines;
}

// Where parse_records publishes its records while it parses (DatasetReading): every
// `every` records (>= 1) and never the final count, which the caller gives at close().
template <class Record>
struct Publication {
  RecordFeed<Record>* feed = nullptr;
  std::size_t every = 0;
};

// The common loop of every record file: header, rows, time order, as an object so that one
// thread can parse two files in turn (imu.csv and wheel.csv, DatasetReading): step() parses
// up to the first record at or after a time. With a publication, the records are handed to
// the feed's consumer while the loop runs: `out` is reserved for every line of the text before
// the first row, so it never reallocates (the consumer reads the attached storage), and it is
// not shrunk afterwards.
template <class Record, class ParseRow>
class RecordParse {
 public:
  RecordParse(std::string_view text, const std::string& file, std::span<const ColumnSpec> columns,
              bool strict_time, IssueLog& log, std::vector<Record>& out, ParseRow parse_row,
              const Publication<Record>& publication)
      : csv_(text, file, columns, log),
        log_(log),
        out_(out),
        parse_row_(std::move(parse_row)),
        feed_(publication.feed),
        every_(publication.every),
        until_publish_(publication.every),
        order_(strict_time),
        row_(csv_, log),
        done_(!csv_.ok()) {
    if (done_) return;
    out.reserve(count_lines(text));
    core::advise_huge_pages(out);  // the 1-hour imu.csv's 20 MB: 10 faults instead of 5 000
    if (feed_ != nullptr) {
      TAGNAV_CHECK(out.empty() && every_ >= 1, "a published parse starts empty");
      feed_->attach(out.data(), out.capacity());
    }
  }
  RecordParse(const RecordParse&) = delete;  // row_ refers to csv_
  RecordParse& operator=(const RecordParse&) = delete;

  // Parses rows until a record at or after `until_t` is taken (true) or the text ends (false).
  bool step(double until_t = std::numeric_limits<double>::infinity()) {
    if (done_) return false;
    while (csv_.next()) {
      if (feed_ != nullptr && !failed_ && log_.error_count() > 0) {
        // The file will be refused (every error is still collected, for the exact report):
        // the consumer may stop (EventStream ends a stream over a failed feed).
        feed_->fail();
        failed_ = true;
      }
      Record record;
      if (!parse_row_(row_, record)) continue;
      if (!order_.accept(record.t, csv_, log_)) continue;
      last_t_ = record.t;
      if (feed_ != nullptr) {
        // A data row is a line: the reserve holds them all (count_lines counts one more).
        TAGNAV_CHECK(out_.size() < out_.capacity(), "a published record vector must not move");
        out_.push_back(record);
        if (--until_publish_ == 0) {
          feed_->publish(out_.size());
          until_publish_ = every_;
        }
      } else {
        out_.push_back(record);
      }
      if (record.t >= until_t) return true;
    }
    done_ = true;
    return false;
  }

  // Time of the last record taken; -infinity before the first.
  [[nodiscard]] double last_t() const noexcept { return last_t_; }

  // After the last step: the "no data rows" warning, the memory given back; the data rows.
  std::size_t finish() {
    if (!csv_.ok()) return 0;
    if (csv_.rows() == 0) log_.warning(csv_.file(), csv_.header_line(), "", "no data rows");
    // Comment lines make the reserve an over-estimate; give memory back only when it matters
    // (a shrink copies the whole vector).
    if (feed_ == nullptr && out_.capacity() > out_.size() + out_.size() / 4 + 1024) {
      out_.shrink_to_fit();
    }
    return csv_.rows();
  }

 private:
  CsvReader csv_;
  IssueLog& log_;
  std::vector<Record>& out_;
  ParseRow parse_row_;
  RecordFeed<Record>* feed_;
  std::size_t every_;
  std::size_t until_publish_;
  TimeOrder order_;
  Row row_;
  bool done_;
  bool failed_ = false;
  double last_t_ = -std::numeric_limits<double>::infinity();
};

// A parse run through the whole text; its data rows.
template <class Parse>
std::size_t parse_to_end(Parse& parse) {
  while (parse.step()) {
  }
  return parse.finish();
}

// A whole file in one pass.
template <class Record, class ParseRow>
std::size_t parse_records(std::string_view text, const std::string& file,
                          std::span<const ColumnSpec> columns, bool strict_time, IssueLog& log,
                          std::vector<Record>& out, ParseRow&& parse_row,
                          const Publication<Record>& publication = {}) {
  RecordParse<Record, std::decay_t<ParseRow>> parse(text, file, columns, strict_time, log, out,
                                                    std::forward<ParseRow>(parse_row), publication);
  return parse_to_end(parse);
}

constexpr std::array<ColumnSpec, 7> kImuColumns{
    {{"t"}, {"ax"}, {"ay"}, {"az"}, {"gx"}, {"gy"}, {"gz"}}};
constexpr std::array<ColumnSpec, 2> kWheelColumns{{{"t"}, {"speed"}}};
constexpr std::array<ColumnSpec, 2> kCompassColumns{{{"t"}, {"yaw"}}};
constexpr std::array<ColumnSpec, 4> kRfidColumns{{{"t"}, {"antenna"}, {"tag_id"}, {"rssi"}}};
constexpr std::array<ColumnSpec, 7> kGroundTruthColumns{
    {{"t"}, {"x"}, {"y"}, {"z"}, {"yaw"}, {"speed"}, {"lane", false}}};
enum TagSlot : std::size_t { kTagId, kX, kY, kZ, kLat, kLon, kH, kR1, kTxInterval, kBoundary };
constexpr std::array<ColumnSpec, 10> kTagColumns{{{"tag_id"},
                                                  {"x", false},
                                                  {"y", false},
                                                  {"z", false},
                                                  {"lat", false},
                                                  {"lon", false},
                                                  {"h", false},
                                                  {"r1", false},
                                                  {"tx_interval", false},
                                                  {"boundary", false}}};

constexpr const char* kYawUnit = "rad (yaw from east, counter-clockwise; degrees?)";

// imu.csv's and wheel.csv's rows.
constexpr auto kImuRow = [](const Row& row, ImuRecord& r) {
  bool ok = row.within(0, r.t, plausibility::kTime);
  for (Eigen::Index i = 0; i < 3; ++i) {
    ok &= row.within(1 + static_cast<std::size_t>(i), r.accel[i], plausibility::kAccel[i]);
  }
  for (Eigen::Index i = 0; i < 3; ++i) {
    ok &= row.within(4 + static_cast<std::size_t>(i), r.gyro[i], plausibility::kGyro[i]);
  }
  return ok;
};
constexpr auto kWheelRow = [](const Row& row, WheelRecord& r) {
  bool ok = row.within(0, r.t, plausibility::kTime);
  ok &= row.within(1, r.speed, plausibility::kSpeed);
  return ok;
};

// imu.csv's and wheel.csv's parses: one spec each for a file read in one pass (parse_imu,
// parse_wheel) and for the two read in turn (DirectoryRead::parse_imu_and_wheel).
using ImuParse = RecordParse<ImuRecord, decltype(kImuRow)>;
using WheelParse = RecordParse<WheelRecord, decltype(kWheelRow)>;

ImuParse imu_parse(std::string_view text, const std::string& file, IssueLog& log,
                   std::vector<ImuRecord>& out, const Publication<ImuRecord>& publication) {
  return {text, file, kImuColumns, true, log, out, kImuRow, publication};
}

WheelParse wheel_parse(std::string_view text, const std::string& file, IssueLog& log,
                       std::vector<WheelRecord>& out, const Publication<WheelRecord>& publication) {
  return {text, file, kWheelColumns, true, log, out, kWheelRow, publication};
}

void parse_imu(std::string_view text, const std::string& file, IssueLog& log,
               std::vector<ImuRecord>& out, const Publication<ImuRecord>& publication = {}) {
  ImuParse parse = imu_parse(text, file, log, out, publication);
  parse_to_end(parse);
}

void parse_wheel(std::string_view text, const std::string& file, IssueLog& log,
                 std::vector<WheelRecord>& out, const Publication<WheelRecord>& publication = {}) {
  WheelParse parse = wheel_parse(text, file, log, out, publication);
  parse_to_end(parse);
}

void parse_compass(std::string_view text, const std::string& file, IssueLog& log,
                   std::vector<CompassRecord>& out) {
  parse_records(text, file, kCompassColumns, true, log, out, [](const Row& row, CompassRecord& r) {
    bool ok = row.within(0, r.t, plausibility::kTime);
    ok &= row.within(1, r.yaw, plausibility::kYaw);
    return ok;
  });
}

// The antenna column of rfid.csv and ranges.csv: an index declared in dataset.yaml.
class AntennaColumn {
 public:
  explicit AntennaColumn(const DatasetMeta& meta)
      : antennas_(static_cast<std::int64_t>(meta.antennas.size())),
        what_(antennas_ == 0
                  ? std::string("dataset.yaml vehicle.antennas declares none")
                  : "dataset.yaml vehicle.antennas declares 0.." + std::to_string(antennas_ - 1)) {}

  bool read(const Row& row, std::size_t slot, int& out) const {
    std::int64_t antenna = 0;
    if (!row.integer(slot, antenna, 0, std::numeric_limits<int>::max(),
                     "a non-negative antenna index")) {
      return false;
    }
    if (antenna >= antennas_) {
      row.error(slot, "antenna " + std::to_string(antenna) + " not declared (" + what_ + ")");
      return false;
    }
    out = static_cast<int>(antenna);
    return true;
  }

 private:
  std::int64_t antennas_;
  std::string what_;
};

// The tag_id column of rfid.csv and ranges.csv: an id of tags.csv (not checked when null).
bool read_known_tag(const Row& row, std::size_t slot, const std::unordered_set<TagId>* known_tags,
                    TagId& out) {
  if (!row.tag_id(slot, out)) return false;
  if (known_tags != nullptr && known_tags->count(out) == 0) {
    row.error(slot, "unknown tag id " + std::to_string(out) + " (not in tags.csv)");
    return false;
  }
  return true;
}

void parse_rfid(std::string_view text, const std::string& file, IssueLog& log,
                const DatasetMeta& meta, const std::unordered_set<TagId>* known_tags,
                std::vector<RfidRecord>& out) {
  const AntennaColumn antennas(meta);
  const std::string rssi_unit(to_string(meta.rssi_unit));
  parse_records(text, file, kRfidColumns, false, log, out, [&](const Row& row, RfidRecord& r) {
    bool ok = row.within(0, r.t, plausibility::kTime);
    ok &= antennas.read(row, 1, r.antenna);
    ok &= read_known_tag(row, 2, known_tags, r.tag_id);
    ok &= row.number(3, r.rssi, meta.rssi_min, meta.rssi_max, rssi_unit + " (dataset.yaml rssi)",
                     "declared RSSI");
    return ok;
  });
}

// ----- format version 2: ranges.csv, gnss.csv, odometry.csv, position-only ground truth ----

// Which columns of a spec the header of `text` has. The header is parsed a second time into
// a scratch log (parse_records reports its problems once); nullopt when it is unusable.
struct HeaderColumns {
  std::array<bool, CsvReader::kMaxSlots> has{};
  std::size_t line = 0;
};
std::optional<HeaderColumns> header_columns(std::string_view text, const std::string& file,
                                            std::span<const ColumnSpec> columns) {
  IssueLog scratch;
  const CsvReader header(text, file, columns, scratch);
  if (!header.ok()) return std::nullopt;
  HeaderColumns out;
  out.line = header.header_line();
  for (std::size_t slot = 0; slot < columns.size(); ++slot) out.has[slot] = header.has(slot);
  return out;
}

// The ENU frame about the dataset origin for a file with geodetic positions (`needed_by`
// says which; io/geodetic.hpp); nullopt, logged against dataset.yaml, when the origin is
// missing or invalid.
std::optional<geo::LocalFrame> origin_frame(const DatasetMeta& meta, const std::string& yaml_file,
                                            std::string_view needed_by, IssueLog& log) {
  try {
    return io::origin_frame(meta, needed_by);
  } catch (const Error& e) {
    log.error(yaml_file, 0, "origin", e.issues().front().message);
    return std::nullopt;
  }
}

// A stated 1-sigma: within `limit` (from 0) and > 0, since a sigma of 0 would make the
// measurement exact.
bool positive_sigma(const Row& row, std::size_t slot, double& out, const FieldLimit& limit) {
  if (!row.within(slot, out, limit)) return false;
  if (out > 0.0) return true;
  row.error(slot,
            "0 is not a usable 1-sigma (expected > 0 m; leave the field empty when it is "
            "not stated)");
  return false;
}

enum GroundTruthSlot : std::size_t { kTruthT, kTruthX, kTruthY, kTruthZ, kTruthYaw, kTruthSpeed };
// Version 2: position only is enough; yaw and speed are derived when absent.
constexpr std::array<ColumnSpec, 7> kGroundTruthColumnsV2{
    {{"t"}, {"x"}, {"y"}, {"z"}, {"yaw", false}, {"speed", false}, {"lane", false}}};

struct GroundTruthColumnsRead {
  bool yaw_derived = false;
  bool speed_derived = false;
};

GroundTruthColumnsRead parse_groundtruth(std::string_view text, const std::string& file,
                                         IssueLog& log, const DatasetMeta& meta,
                                         std::vector<GroundTruthRecord>& out) {
  const std::int64_t max_lane =
      meta.road ? static_cast<std::int64_t>(meta.road->lane_widths_m.size()) - 1 : kMaxLaneIndex;
  const std::string lane_what = meta.road
                                    ? "a lane of the road in dataset.yaml, or -1 when off the road"
                                    : "a lane index, or -1 when off the road";
  // Version 1 requires yaw and speed (read unchanged); version 2 derives an absent column.
  const bool v2 = meta.format_version >= 2;
  const std::span<const ColumnSpec> columns =
      v2 ? std::span<const ColumnSpec>(kGroundTruthColumnsV2)
         : std::span<const ColumnSpec>(kGroundTruthColumns);
  GroundTruthColumnsRead read;
  std::size_t header_line = 0;
  if (v2) {
    if (const auto header = header_columns(text, file, columns)) {
      read.yaw_derived = !header->has[kTruthYaw];
      read.speed_derived = !header->has[kTruthSpeed];
      header_line = header->line;
    }
  }
  parse_records(text, file, columns, true, log, out, [&](const Row& row, GroundTruthRecord& r) {
    bool ok = row.symmetric(kTruthT, r.t, limits::kMaxAbsTime_s, "s");
    for (Eigen::Index i = 0; i < 3; ++i) {
      ok &= row.symmetric(kTruthX + static_cast<std::size_t>(i), r.position[i],
                          limits::kMaxAbsCoordinate_m, "m");
    }
    if (!read.yaw_derived) ok &= row.symmetric(kTruthYaw, r.yaw, limits::kMaxAbsYaw_rad, kYawUnit);
    if (!read.speed_derived) {
      ok &= row.symmetric(kTruthSpeed, r.speed, limits::kMaxAbsSpeed_mps, "m/s");
    }
    r.lane = -1;
    std::int64_t lane = -1;
    if (row.has_value(6)) {
      ok &= row.integer(6, lane, -1, max_lane, lane_what);
      r.lane = static_cast<int>(lane);
    }
    return ok;
  });
  if (read.yaw_derived || read.speed_derived) {
    derive_groundtruth_motion(out, read.yaw_derived, read.speed_derived);
    const std::string which =
        read.yaw_derived && read.speed_derived ? "yaw,speed" : (read.yaw_derived ? "yaw" : "speed");
    log.warning(file, header_line, which,
                "column absent: derived from the positions (finite differences, "
                "docs/dataset-format.md \"Position only\")");
  }
  return read;
}

constexpr std::array<ColumnSpec, 3> kOdometryColumns{{{"t"}, {"speed_mps"}, {"yaw_rate_rad_s"}}};

void parse_odometry(std::string_view text, const std::string& file, IssueLog& log,
                    std::vector<OdometryRecord>& out) {
  parse_records(text, file, kOdometryColumns, true, log, out,
                [](const Row& row, OdometryRecord& r) {
                  bool ok = row.within(0, r.t, plausibility::kTime);
                  ok &= row.within(1, r.speed_mps, plausibility::kOdometrySpeed);
                  ok &= row.within(2, r.yaw_rate_rad_s, plausibility::kYawRate);
                  return ok;
                });
}

constexpr std::array<ColumnSpec, 5> kRangeColumns{
    {{"t"}, {"antenna"}, {"tag_id"}, {"range_m"}, {"range_sigma_m", false}}};

// Time non-decreasing, as rfid.csv: one epoch of a ranging radio measures several anchors.
void parse_ranges(std::string_view text, const std::string& file, IssueLog& log,
                  const DatasetMeta& meta, const std::unordered_set<TagId>* known_tags,
                  std::vector<RangeRecord>& out) {
  const AntennaColumn antennas(meta);
  parse_records(text, file, kRangeColumns, false, log, out, [&](const Row& row, RangeRecord& r) {
    bool ok = row.within(0, r.t, plausibility::kTime);
    ok &= antennas.read(row, 1, r.antenna);
    ok &= read_known_tag(row, 2, known_tags, r.tag_id);
    ok &= row.within(3, r.range_m, plausibility::kRange);
    r.sigma_m = 0.0;  // not stated
    if (row.has_value(4)) ok &= positive_sigma(row, 4, r.sigma_m, plausibility::kRangeSigma);
    return ok;
  });
}

enum GnssSlot : std::size_t {
  kGnssT,
  kGnssX,
  kGnssY,
  kGnssZ,
  kGnssLat,
  kGnssLon,
  kGnssH,
  kGnssSigmaH,
  kGnssSigmaV,
  kGnssSpeed,
  kGnssCourse,
  kGnssCourseDeg,  // refused by name: degrees from north would be misread
  kGnssCourseBare,
  kGnssHeading,
};
constexpr std::array<ColumnSpec, 14> kGnssColumns{{{"t"},
                                                   {"x", false},
                                                   {"y", false},
                                                   {"z", false},
                                                   {"lat", false},
                                                   {"lon", false},
                                                   {"h", false},
                                                   {"sigma_h_m"},
                                                   {"sigma_v_m", false},
                                                   {"speed_mps", false},
                                                   {"course_rad", false},
                                                   {"course_deg", false},
                                                   {"course", false},
                                                   {"heading", false}}};

void parse_gnss(std::string_view text, const std::string& file, IssueLog& log,
                const DatasetMeta& meta, const std::string& yaml_file,
                std::vector<GnssRecord>& out) {
  const auto header = header_columns(text, file, kGnssColumns);
  if (!header) {
    // Let the common loop report the unusable header (empty file, missing sigma_h_m, ...).
    parse_records(text, file, kGnssColumns, true, log, out,
                  [](const Row&, GnssRecord&) { return false; });
    return;
  }
  const auto& has = header->has;
  const std::size_t line = header->line;
  bool header_ok = true;
  for (const std::size_t slot : {kGnssCourseDeg, kGnssCourseBare, kGnssHeading}) {
    if (!has[slot]) continue;
    log.error(file, line, kGnssColumns[slot].name,
              "not accepted: give course_rad, the course over ground in radians from east, "
              "counter-clockwise (course_rad = pi/2 - course_deg * pi/180 for a receiver's "
              "degrees clockwise from north)");
    header_ok = false;
  }
  const bool enu = has[kGnssX] || has[kGnssY] || has[kGnssZ];
  const bool geodetic = has[kGnssLat] || has[kGnssLon] || has[kGnssH];
  if (enu && geodetic) {
    log.error(file, line, "x,y",
              "both x,y[,z] and lat,lon[,h] columns given (expected one of them)");
    header_ok = false;
  } else if (!enu && !geodetic) {
    log.error(file, line, "x,y",
              "missing position columns (expected x,y[,z] in ENU metres or lat,lon[,h] in WGS-84 "
              "degrees and metres)");
    header_ok = false;
  } else if (enu && !(has[kGnssX] && has[kGnssY])) {
    log.error(file, line, "x,y", "incomplete position columns (expected x,y[,z])");
    header_ok = false;
  } else if (geodetic && !(has[kGnssLat] && has[kGnssLon])) {
    log.error(file, line, "lat,lon", "incomplete position columns (expected lat,lon[,h])");
    header_ok = false;
  }
  if (!header_ok) return;
  std::optional<geo::LocalFrame> frame;
  if (geodetic) {
    frame = origin_frame(meta, yaml_file, "gnss.csv gives lat,lon", log);
    if (!frame) return;
  }
  const std::size_t first = geodetic ? kGnssLat : kGnssX;
  const std::size_t second = geodetic ? kGnssLon : kGnssY;
  const std::size_t height_slot = geodetic ? kGnssH : kGnssZ;
  parse_records(text, file, kGnssColumns, true, log, out, [&](const Row& row, GnssRecord& r) {
    bool ok = row.within(kGnssT, r.t, plausibility::kTime);
    bool position_ok = true;
    for (const std::size_t slot : {first, second}) {
      if (row.has_value(slot)) continue;
      row.error(slot,
                "missing value (expected a number: every row is a fix; a GNSS outage is "
                "the absence of rows)");
      position_ok = false;
    }
    const bool height = row.has_value(height_slot);
    const bool sigma_v = row.has_value(kGnssSigmaV);
    if (height && !sigma_v) {
      row.error(kGnssSigmaV,
                "missing value: a height needs its 1-sigma (expected sigma_v_m > 0 "
                "m, or an empty height for a 2-D fix)");
      ok = false;
    } else if (sigma_v && !height) {
      row.error(height_slot,
                "missing value: sigma_v_m is given without a height (expected "
                "both, or neither for a 2-D fix)");
      ok = false;
    }
    Eigen::Vector3d position = Eigen::Vector3d::Zero();
    if (position_ok && geodetic) {
      Eigen::Vector3d lat_lon_h = Eigen::Vector3d::Zero();
      position_ok &= row.within(kGnssLat, lat_lon_h.x(), plausibility::kLatitude);
      position_ok &= row.within(kGnssLon, lat_lon_h.y(), plausibility::kLongitude);
      if (height) position_ok &= row.within(kGnssH, lat_lon_h.z(), plausibility::kGeodeticHeight);
      if (position_ok) {
        // The live stream's gnss_wgs84 line converts with the same call (io/geodetic.hpp).
        const EnuPosition fix =
            gnss_fix_to_enu(*frame, lat_lon_h.x(), lat_lon_h.y(),
                            height ? std::optional<double>(lat_lon_h.z()) : std::nullopt);
        if (!fix.error.empty()) {
          row.error(kGnssLat, fix.error);
          position_ok = false;
        }
        position = fix.position;
      }
    } else if (position_ok) {
      position_ok &= row.within(kGnssX, position.x(), plausibility::kPosition[0]);
      position_ok &= row.within(kGnssY, position.y(), plausibility::kPosition[1]);
      if (height) position_ok &= row.within(kGnssZ, position.z(), plausibility::kPosition[2]);
    }
    if (!height) position.z() = 0.0;  // the record's "no height" (sigma_v_m = 0)
    r.position = position;
    ok &= position_ok;
    if (!row.has_value(kGnssSigmaH)) {
      row.error(kGnssSigmaH, "missing value (expected the fix's horizontal 1-sigma > 0 m)");
      ok = false;
    } else {
      ok &= positive_sigma(row, kGnssSigmaH, r.sigma_h_m, plausibility::kSigmaH);
    }
    r.sigma_v_m = 0.0;
    if (height && sigma_v)
      ok &= positive_sigma(row, kGnssSigmaV, r.sigma_v_m, plausibility::kSigmaV);
    std::optional<double> value;
    ok &= row.optional_number(kGnssSpeed, value, plausibility::kGroundSpeed.lo,
                              plausibility::kGroundSpeed.hi, plausibility::kGroundSpeed.unit);
    r.speed_mps = value;
    ok &= row.optional_number(kGnssCourse, value, plausibility::kCourse.lo,
                              plausibility::kCourse.hi, plausibility::kCourse.unit);
    r.course_rad = value;
    return ok;
  });
}

// tags.csv -> tags (duplicates dropped after the first, with an error); returns false when
// the header makes the file unreadable.
void parse_tags(std::string_view text, const std::string& file, IssueLog& log,
                const DatasetMeta& meta, const std::string& yaml_file,
                std::vector<site::Tag>& out) {
  CsvReader csv(text, file, kTagColumns, log);
  if (!csv.ok()) return;
  const bool enu = csv.has(kX) || csv.has(kY) || csv.has(kZ);
  const bool geodetic = csv.has(kLat) || csv.has(kLon) || csv.has(kH);
  if (enu && geodetic) {
    log.error(file, csv.header_line(), "x,y,z",
              "both x,y,z and lat,lon,h columns given (expected one of them)");
    return;
  }
  if (enu && !(csv.has(kX) && csv.has(kY) && csv.has(kZ))) {
    log.error(file, csv.header_line(), "x,y,z", "incomplete position columns (expected x,y,z)");
    return;
  }
  if (geodetic && !(csv.has(kLat) && csv.has(kLon) && csv.has(kH))) {
    log.error(file, csv.header_line(), "lat,lon,h",
              "incomplete position columns (expected lat,lon,h)");
    return;
  }
  if (!enu && !geodetic) {
    log.error(file, csv.header_line(), "x,y,z",
              "missing position columns (expected x,y,z in ENU metres or lat,lon,h in WGS-84 "
              "degrees and metres)");
    return;
  }
  std::optional<geo::LocalFrame> frame;
  if (geodetic) {
    frame = origin_frame(meta, yaml_file, "tags.csv gives lat,lon,h", log);
    if (!frame) return;
  }
  std::unordered_map<TagId, std::size_t> first_line;
  const Row row(csv, log);
  const std::string rssi_unit(to_string(meta.rssi_unit));
  while (csv.next()) {
    site::Tag tag;
    bool ok = row.tag_id(kTagId, tag.id);
    Eigen::Vector3d position;
    if (geodetic) {
      ok &= row.within(kLat, position.x(), plausibility::kLatitude);
      ok &= row.within(kLon, position.y(), plausibility::kLongitude);
      ok &= row.within(kH, position.z(), plausibility::kGeodeticHeight);
    } else {
      ok &= row.symmetric(kX, position.x(), limits::kMaxAbsCoordinate_m, "m");
      ok &= row.symmetric(kY, position.y(), limits::kMaxAbsCoordinate_m, "m");
      ok &= row.symmetric(kZ, position.z(), limits::kMaxAbsCoordinate_m, "m");
    }
    ok &= row.optional_number(kR1, tag.r1, meta.rssi_min, meta.rssi_max,
                              rssi_unit + " (dataset.yaml rssi)", "declared RSSI");
    ok &= row.optional_number(kTxInterval, tag.tx_interval_s, 1e-6, limits::kMaxTxInterval_s, "s");
    if (csv.has(kBoundary) && !csv.field(kBoundary).empty()) {
      std::int64_t boundary = -1;
      ok &= row.integer(kBoundary, boundary, -1, kMaxBoundaryIndex,
                        "a lane boundary / wall index, or -1 when unknown");
      tag.boundary = static_cast<int>(boundary);
    }
    if (!ok) continue;
    if (frame) {
      const EnuPosition converted = geodetic_to_enu(*frame, position);
      if (!converted.error.empty()) {
        row.error(kLat, converted.error);
        continue;
      }
      position = converted.position;
    }
    tag.position_enu = position;
    const auto [it, inserted] = first_line.emplace(tag.id, csv.line());
    if (!inserted) {
      row.error(kTagId, "duplicate tag id " + std::to_string(tag.id) + " (first on line " +
                            std::to_string(it->second) + ")");
      continue;
    }
    out.push_back(std::move(tag));
  }
  if (csv.rows() == 0) log.warning(file, csv.header_line(), "", "no data rows");
}

}  // namespace

namespace {
// What a read takes: the site only (read_dataset_site), the site and the sensor files
// (read_dataset_inputs, DatasetReading), or everything including groundtruth.csv.
enum class Parts { kSite, kInputs, kAll };

// One read of a dataset directory: dataset.yaml first (it declares what the CSV checks need),
// tags.csv, then the sensor files, each into a log of its own. finish() merges them in file
// order, so that a file parsed on another thread (imu.csv) reads in the report as a
// sequential read's would (IssueLog::append keeps the per-file caps).
class DirectoryRead {
 public:
  // imu.csv, wheel.csv, compass.csv, rfid.csv, ranges.csv, gnss.csv, odometry.csv.
  static constexpr std::size_t kSensorFiles = 7;

  // `data` is reset and receives what is read; it must outlive this object.
  DirectoryRead(std::string directory, Dataset& data)
      : directory_(std::move(directory)),
        yaml_file_(path_in(directory_, "dataset.yaml")),
        tags_file_(path_in(directory_, "tags.csv")),
        data_(data) {
    data_ = Dataset{};
  }

  // dataset.yaml and tags.csv; false when `directory` is not a directory (nothing else to
  // read then).
  bool read_site();

  // The sensor files (and groundtruth.csv for Parts::kAll); a large imu.csv is split across
  // this thread and a second one.
  void read_sensors(Parts parts);

  // Loads sensor file i (0 = imu.csv, file order of the report) into `buffer` with its
  // bookkeeping (format version, presence, the absent / not-read warnings); true when there
  // is text to parse.
  bool load_sensor(std::size_t i, FileBuffer& buffer);

  // Parses sensor file i; imu.csv's (wheel.csv's) records published as they are parsed when
  // `imu` (`wheel`) has a feed. Sensor 0 touches only data.imu and imu.csv's log, sensor 1
  // only data.wheel and wheel.csv's log, so each may run on another thread while this one
  // reads the others.
  void parse_sensor(std::size_t i, std::string_view text, const Publication<ImuRecord>& imu = {},
                    const Publication<WheelRecord>& wheel = {});

  // imu.csv's and wheel.csv's texts (each absent when not loaded) parsed on the calling
  // thread in turn, both published.
  void parse_imu_and_wheel(std::optional<std::string_view> imu,
                           std::optional<std::string_view> wheel,
                           const Publication<ImuRecord>& imu_publication,
                           const Publication<WheelRecord>& wheel_publication);

  // load_sensor + parse_sensor.
  void read_sensor(std::size_t i) {
    FileBuffer buffer;
    if (load_sensor(i, buffer)) parse_sensor(i, buffer.view());
  }

  // An error in the files read so far; imu.csv's and wheel.csv's logs only when `with_imu` /
  // `with_wheel` (the caller knows no other thread is writing it).
  [[nodiscard]] bool has_errors(bool with_imu, bool with_wheel) const {
    if (log_.error_count() > 0) return true;
    for (std::size_t i = 0; i < sensor_logs_.size(); ++i) {
      if ((i == 0 && !with_imu) || (i == 1 && !with_wheel)) continue;
      if (sensor_logs_[i].error_count() > 0) return true;
    }
    return groundtruth_log_.error_count() > 0;
  }

  // Everything logged, in file order (the sensors, then groundtruth.csv), into `report`.
  void finish(ValidationReport& report) {
    for (auto& sensor_log : sensor_logs_) log_.append(std::move(sensor_log));
    log_.append(std::move(groundtruth_log_));  // after the sensors, as a sequential read reports
    log_.finish(report);
  }

 private:
  struct SensorFile {
    const char* name = "";
    const char* what = "";
    SensorInfo* info = nullptr;
    bool declared = false;
    int since_version = 1;  // format version that introduced the file
  };

  void read_groundtruth();

  std::string directory_;
  std::string yaml_file_;
  std::string tags_file_;
  Dataset& data_;
  IssueLog log_;
  std::array<SensorFile, kSensorFiles> sensors_{};
  std::array<IssueLog, kSensorFiles> sensor_logs_;
  IssueLog groundtruth_log_;
  bool have_tags_ = false;
  std::unordered_set<TagId> tag_ids_;
};

bool DirectoryRead::read_site() {
  std::error_code ec;
  if (!std::filesystem::is_directory(directory_, ec)) {
    log_.error(directory_, 0, "", "not a dataset directory (expected a folder with dataset.yaml)");
    return false;
  }

  // dataset.yaml (required).
  detail::DeclaredSensors declared;
  {
    FileBuffer buffer;
    switch (load_file(yaml_file_, buffer, log_)) {
      case Load::kAbsent:
        log_.error(yaml_file_, 0, "", "missing (every dataset directory needs dataset.yaml)");
        break;
      case Load::kFailed:
        break;
      case Load::kLoaded:
        if (buffer.size() > kMaxYamlBytes) {
          log_.error(yaml_file_, 0, "",
                     "too large (" + std::to_string(buffer.size()) + " bytes, at most " +
                         std::to_string(kMaxYamlBytes) + ")");
        } else {
          detail::read_meta(buffer.view(), yaml_file_, log_, data_.meta, declared);
        }
        break;
    }
  }

  // tags.csv (optional, but rfid.csv needs it).
  {
    FileBuffer buffer;
    const Load load = load_file(tags_file_, buffer, log_);
    if (load == Load::kLoaded) {
      have_tags_ = true;
      std::vector<site::Tag> tags;
      parse_tags(buffer.view(), tags_file_, log_, data_.meta, yaml_file_, tags);
      tag_ids_.reserve(tags.size());
      for (const auto& tag : tags) tag_ids_.insert(tag.id);
      try {
        data_.tags = site::TagDatabase(std::move(tags));
      } catch (const Error& e) {
        for (const auto& issue : e.issues())
          log_.error(tags_file_, issue.where.line, issue.where.field, issue.message);
      }
    }
    have_tags_ = have_tags_ || load == Load::kFailed;
  }

  sensors_ = {{{"imu.csv", "IMU", &data_.meta.imu, declared.imu, 1},
               {"wheel.csv", "wheel speed", &data_.meta.wheel, declared.wheel, 1},
               {"compass.csv", "compass", &data_.meta.compass, declared.compass, 1},
               {"rfid.csv", "RFID", &data_.meta.rfid, declared.rfid, 1},
               {"ranges.csv", "range", &data_.meta.ranges, declared.ranges, 2},
               {"gnss.csv", "GNSS", &data_.meta.gnss, declared.gnss, 2},
               {"odometry.csv", "odometry", &data_.meta.odometry, declared.odometry, 2}}};
  return true;
}

bool DirectoryRead::load_sensor(std::size_t i, FileBuffer& buffer) {
  const SensorFile& sensor = sensors_[i];
  IssueLog& sensor_log = sensor_logs_[i];
  const std::string file = path_in(directory_, sensor.name);
  const Load load = load_file(file, buffer, sensor_log);
  if (sensor.since_version > data_.meta.format_version) {
    // A version-1 dataset is read as version 1 was: without the newer files.
    sensor.info->present = false;
    if (load != Load::kAbsent) {
      sensor_log.warning(file, 0, "",
                         std::string("not read: dataset format version ") +
                             std::to_string(data_.meta.format_version) + " has no " + sensor.name +
                             " (set 'format_version: " + std::to_string(sensor.since_version) +
                             "' in dataset.yaml to read it)");
    }
    return false;
  }
  sensor.info->present = load != Load::kAbsent;
  if (load == Load::kAbsent) {
    // The version-2 sensors are optional extras: absent is only worth a word when declared.
    if (sensor.since_version == 1 || sensor.declared) {
      sensor_log.warning(
          file, 0, "",
          std::string("absent: the dataset has no ") + sensor.what + " data" +
              (sensor.declared ? " although dataset.yaml declares it under sensors" : ""));
    }
    return false;
  }
  return load != Load::kFailed;
}

void DirectoryRead::parse_sensor(std::size_t i, std::string_view text,
                                 const Publication<ImuRecord>& imu,
                                 const Publication<WheelRecord>& wheel) {
  IssueLog& sensor_log = sensor_logs_[i];
  const std::string file = path_in(directory_, sensors_[i].name);
  const std::unordered_set<TagId>* known_tags = have_tags_ ? &tag_ids_ : nullptr;
  switch (i) {
    case 0:
      parse_imu(text, file, sensor_log, data_.imu, imu);
      break;
    case 1:
      parse_wheel(text, file, sensor_log, data_.wheel, wheel);
      break;
    case 2:
      parse_compass(text, file, sensor_log, data_.compass);
      break;
    case 3:
      if (!have_tags_) {
        sensor_log.error(tags_file_, 0, "",
                         "missing: rfid.csv refers to tag ids, which tags.csv defines");
      }
      parse_rfid(text, file, sensor_log, data_.meta, known_tags, data_.rfid);
      break;
    case 4:
      if (!have_tags_) {
        sensor_log.error(tags_file_, 0, "",
                         "missing: ranges.csv refers to tag / anchor ids, which tags.csv "
                         "defines with their positions");
      }
      parse_ranges(text, file, sensor_log, data_.meta, known_tags, data_.ranges);
      break;
    case 5:
      parse_gnss(text, file, sensor_log, data_.meta, yaml_file_, data_.gnss);
      break;
    default:
      parse_odometry(text, file, sensor_log, data_.odometry);
      break;
  }
}

void DirectoryRead::parse_imu_and_wheel(std::optional<std::string_view> imu_text,
                                        std::optional<std::string_view> wheel_text,
                                        const Publication<ImuRecord>& imu_publication,
                                        const Publication<WheelRecord>& wheel_publication) {
  if (!imu_text || !wheel_text) {
    if (imu_text) parse_sensor(0, *imu_text, imu_publication);
    if (wheel_text) parse_sensor(1, *wheel_text, {}, wheel_publication);
    return;
  }
  ImuParse imu = imu_parse(*imu_text, path_in(directory_, sensors_[0].name), sensor_logs_[0],
                           data_.imu, imu_publication);
  WheelParse wheel = wheel_parse(*wheel_text, path_in(directory_, sensors_[1].name),
                                 sensor_logs_[1], data_.wheel, wheel_publication);
  // The wheel rows up to the last IMU row's time, then the IMU rows this much further: both
  // feeds advance together, so the estimation (which takes the events in time order) waits
  // for neither longer than a publication. Every step takes at least one line.
  constexpr double kImuLead_s = 1.0;
  constexpr double kToTheEnd = std::numeric_limits<double>::infinity();
  bool imu_more = true;
  bool wheel_more = true;
  while (imu_more || wheel_more) {
    if (imu_more) imu_more = imu.step(wheel_more ? wheel.last_t() + kImuLead_s : kToTheEnd);
    if (wheel_more) wheel_more = wheel.step(imu_more ? imu.last_t() : kToTheEnd);
  }
  (void)imu.finish();
  (void)wheel.finish();
}

void DirectoryRead::read_groundtruth() {
  const std::string file = path_in(directory_, "groundtruth.csv");
  FileBuffer buffer;
  if (load_file(file, buffer, groundtruth_log_) == Load::kLoaded) {
    const GroundTruthColumnsRead read =
        parse_groundtruth(buffer.view(), file, groundtruth_log_, data_.meta, data_.groundtruth);
    data_.groundtruth_yaw_derived = read.yaw_derived;
    data_.groundtruth_speed_derived = read.speed_derived;
  }
}

void DirectoryRead::read_sensors(Parts parts) {
  // imu.csv (in a recorded drive two thirds of the bytes: 100 Hz × 7 columns) is parsed on a
  // second thread while this one does the others. The tasks touch disjoint members of
  // `data_` (imu vs. the other sensors and their SensorInfo vs. the ground truth) and only
  // read data_.meta's version, origin, antennas and RSSI range, fixed above.
  // A small imu.csv is parsed on this thread (at imu.get()): below ~1 MB a thread costs
  // more than it saves (test datasets, the fuzz target's inputs; under the sanitizers far
  // more). A large one is split so that both threads finish together: the second thread
  // parses its head, this one the other files and then its tail.
  constexpr std::size_t kImuThreadMinBytes = 1U << 20;
  FileBuffer imu_buffer;
  const bool imu_text = load_sensor(0, imu_buffer);
  const std::string_view imu_all = imu_text ? imu_buffer.view() : std::string_view();
  const bool imu_thread = imu_all.size() >= kImuThreadMinBytes;
  std::size_t tail_at = 0;       // offset of the tail this thread parses (0 = no split)
  std::size_t header_bytes = 0;  // the header line with its newline, put above the tail
  if (imu_thread) {
    // Parse cost per byte relative to imu.csv's, from docs/performance.md "Dataset parsing"
    // (438 / 334 / 172 MB/s per core): the other sensor files 1.3, groundtruth.csv 2.5 (its
    // short numbers cost more per byte).
    double other = 0.0;
    for (std::size_t i = 1; i < sensors_.size(); ++i)
      other += 1.3 * static_cast<double>(file_bytes(path_in(directory_, sensors_[i].name)));
    if (parts == Parts::kAll)
      other += 2.5 * static_cast<double>(file_bytes(path_in(directory_, "groundtruth.csv")));
    const double tail = 0.5 * (static_cast<double>(imu_all.size()) + other) - other;
    const std::size_t header_end = imu_all.find('\n');
    if (tail >= static_cast<double>(kImuThreadMinBytes) && header_end != std::string_view::npos) {
      const std::size_t newline =
          imu_all.find('\n', imu_all.size() - static_cast<std::size_t>(tail));
      if (newline != std::string_view::npos && newline > header_end &&
          newline + 1 < imu_all.size()) {
        tail_at = newline + 1;
        header_bytes = header_end + 1;
      }
    }
  }
  const auto parse_imu_head = [&] {
    if (imu_text) parse_sensor(0, tail_at > 0 ? imu_all.substr(0, tail_at) : imu_all);
  };
  std::vector<ImuRecord> imu_tail;
  IssueLog imu_tail_log;
  std::future<void> imu =
      std::async(imu_thread ? std::launch::async : std::launch::deferred, parse_imu_head);
  std::exception_ptr failure;
  try {
    for (std::size_t i = 1; i < sensors_.size(); ++i) read_sensor(i);
    // groundtruth.csv (optional, silent when absent: recorded drives rarely have it), on
    // this thread while imu.csv is still being parsed: it touches only data_.groundtruth*.
    if (parts == Parts::kAll) read_groundtruth();
    if (tail_at > 0) {
      // The tail under the file's header line, so that it reads as a file of its own.
      std::string text(imu_all.substr(0, header_bytes));
      text += imu_all.substr(tail_at);
      parse_imu(text, path_in(directory_, sensors_[0].name), imu_tail_log, imu_tail);
    }
  } catch (...) {
    failure = std::current_exception();
  }
  imu.get();  // rethrows the IMU task's exception (e.g. bad_alloc), after joining it
  if (failure) std::rethrow_exception(failure);
  if (tail_at > 0) {
    // Both pieces clean and in time order across the cut: the same records as one pass.
    // Anything else (an issue in either, whose line numbers in the tail would be off, or a
    // time step back at the cut) is read again in one pass, for the exact report.
    const bool joined = sensor_logs_[0].empty() && imu_tail_log.empty() && !data_.imu.empty() &&
                        !imu_tail.empty() && imu_tail.front().t > data_.imu.back().t;
    if (joined) {
      data_.imu.insert(data_.imu.end(), imu_tail.begin(), imu_tail.end());
    } else {
      data_.imu.clear();
      sensor_logs_[0] = IssueLog();
      parse_sensor(0, imu_all);
    }
  }
}

ValidationReport validate_parts(const std::string& directory, Dataset* dataset, Parts parts) {
  Dataset local;
  DirectoryRead read(directory, dataset != nullptr ? *dataset : local);
  if (read.read_site() && parts != Parts::kSite) read.read_sensors(parts);
  ValidationReport report;
  read.finish(report);
  return report;
}
}  // namespace

void DatasetReadingOptions::validate() const {
  if (publish_rows < 1) throw Error("", 0, "publish_rows", "must be at least 1 (rows)");
}

// One sensor file parsed on a thread of its own and published through its feed as it is
// parsed (imu.csv; a large wheel.csv).
template <class Record>
struct ReadingThread {
  ~ReadingThread() { join(); }
  void join() {
    if (thread.joinable()) thread.join();
  }
  RecordFeed<Record> feed;
  FileBuffer buffer;  // the file's bytes, parsed in place until the thread is done
  std::thread thread;
  std::future<void> loaded;    // the thread has loaded the file (its SensorInfo set)
  std::exception_ptr failure;  // the thread's exception (e.g. bad_alloc)
};

struct DatasetReading::State {
  State(const std::string& directory) : read(directory, data) {}
  State(const State&) = delete;
  State& operator=(const State&) = delete;
  ~State() {
    imu.join();
    wheel.join();
  }

  // Maps sensor file `sensor` on `reading`'s thread, says when its bookkeeping is done (the
  // SensorInfo, read by the estimators, is set by the load), parses and publishes its rows into
  // `records` (`parse` calls DirectoryRead::parse_sensor with the publication), and unmaps
  // the file when done.
  template <class Record, class Parse>
  void start(ReadingThread<Record>& reading, std::size_t sensor, std::vector<Record>& records,
             std::size_t publish_rows, Parse parse) {
    const Publication<Record> publication{&reading.feed, publish_rows};
    launch(
        reading,
        [this, &reading, sensor, publication, parse](const auto& loaded) {
          const bool text = read.load_sensor(sensor, reading.buffer);
          loaded();
          if (text) parse(reading.buffer.view(), publication);
        },
        [&reading, &records] {
          reading.buffer.release();  // here, not on the caller's thread at the end
          reading.feed.close(records.size());
        });
  }

  // imu.csv and wheel.csv the same way, both on imu's thread, in turn by time
  // (DirectoryRead::parse_imu_and_wheel).
  void start_imu_and_wheel(std::size_t publish_rows) {
    launch(
        imu,
        [this, publish_rows](const auto& loaded) {
          const bool imu_text = read.load_sensor(0, imu.buffer);
          const bool wheel_text = read.load_sensor(1, wheel.buffer);
          loaded();
          read.parse_imu_and_wheel(imu_text ? std::optional(imu.buffer.view()) : std::nullopt,
                                   wheel_text ? std::optional(wheel.buffer.view()) : std::nullopt,
                                   {&imu.feed, publish_rows}, {&wheel.feed, publish_rows});
        },
        [this] {
          imu.buffer.release();
          wheel.buffer.release();
          imu.feed.close(data.imu.size());
          wheel.feed.close(data.wheel.size());
        });
    wheel_writer = &imu.thread;
  }

  // Runs `body(loaded)` on `reading`'s thread (`loaded()`: the files are mapped, their
  // SensorInfo set), keeping its exception (e.g. bad_alloc) in reading.failure, then `close()`,
  // also after a failure: the consumer may be waiting for the next record.
  template <class Record, class Body, class Close>
  static void launch(ReadingThread<Record>& reading, Body body, Close close) {
    std::promise<void> loaded;
    reading.loaded = loaded.get_future();
    reading.thread = std::thread([&reading, body, close, loaded = std::move(loaded)]() mutable {
      try {
        body([&loaded] { loaded.set_value(); });
      } catch (...) {
        reading.failure = std::current_exception();
      }
      close();
    });
  }

  Dataset data;  // before `read`, which refers to it
  DirectoryRead read;
  ReadingThread<ImuRecord> imu;
  // wheel.csv the same way when it is large enough: on a thread of its own, or on imu's.
  ReadingThread<WheelRecord> wheel;
  const std::thread* wheel_writer = nullptr;  // the thread that parses wheel.csv; null: the caller
  bool finished = false;
  std::exception_ptr failure;  // what finish() throws
};

DatasetReading::DatasetReading(const std::string& directory, const DatasetReadingOptions& options)
    : state_(std::make_unique<State>(directory)) {
  options.validate();
  State& state = *state_;
  if (!state.read.read_site()) {
    state.imu.feed.close(0);
    return;
  }
  // Small (or absent, or unreadable): loaded and parsed here, before the other files (a
  // thread costs more than it saves). The size is a stat; the reader's own load decides
  // what the file is.
  const std::uintmax_t imu_bytes = file_bytes(path_in(directory, "imu.csv"));
  const bool imu_threaded = imu_bytes > 0 && imu_bytes >= options.imu_thread_min_bytes;
  if (!imu_threaded) {
    if (state.read.load_sensor(0, state.imu.buffer)) {
      state.read.parse_sensor(0, state.imu.buffer.view());
      state.imu.feed.attach(state.data.imu.data(), state.data.imu.capacity());
    }
    state.imu.feed.close(state.data.imu.size());
  }
  // A large wheel.csv (sensor 1) is parsed off this thread too, so that the estimation need
  // not wait for it (its rows are published as imu.csv's): on a thread of its own where the
  // machine has the cores, otherwise in turn with imu.csv on its thread.
  const std::uintmax_t wheel_bytes = file_bytes(path_in(directory, "wheel.csv"));
  const bool wheel_large = wheel_bytes > 0 && wheel_bytes >= options.wheel_thread_min_bytes;
  const bool wheel_own_thread =
      std::thread::hardware_concurrency() >= options.wheel_thread_min_cores;
  if (imu_threaded && wheel_large && !wheel_own_thread) {
    state.start_imu_and_wheel(options.publish_rows);
  } else {
    if (imu_threaded) {
      // MAP_POPULATE on the second thread: ~10k pages of page table for the hour's 48 MB.
      state.start(state.imu, 0, state.data.imu, options.publish_rows,
                  [&state](std::string_view text, const Publication<ImuRecord>& publication) {
                    state.read.parse_sensor(0, text, publication);
                  });
    }
    if (wheel_large && wheel_own_thread) {
      state.start(state.wheel, 1, state.data.wheel, options.publish_rows,
                  [&state](std::string_view text, const Publication<WheelRecord>& publication) {
                    state.read.parse_sensor(1, text, {}, publication);
                  });
      state.wheel_writer = &state.wheel.thread;
    }
  }
  // The other sensor files meanwhile, on this thread (an exception here joins the threads
  // in ~State before it leaves the constructor).
  for (std::size_t i = 1; i < DirectoryRead::kSensorFiles; ++i) {
    if (i != 1 || state.wheel_writer == nullptr) state.read.read_sensor(i);
  }
  // data.meta.imu and data.meta.wheel complete before the caller reads the metadata (a load
  // that threw leaves its promise broken: its exception comes from finish()).
  if (state.imu.loaded.valid()) state.imu.loaded.wait();
  if (state.wheel.loaded.valid()) state.wheel.loaded.wait();
}

DatasetReading::~DatasetReading() = default;
DatasetReading::DatasetReading(DatasetReading&&) noexcept = default;
DatasetReading& DatasetReading::operator=(DatasetReading&&) noexcept = default;

bool DatasetReading::failed_so_far() const noexcept {
  // imu.csv's (wheel.csv's) log is its thread's until it has joined; without one it is
  // complete.
  const State& state = *state_;
  return state.read.has_errors(!state.imu.thread.joinable(),
                               state.wheel_writer == nullptr || !state.wheel_writer->joinable());
}

const Dataset& DatasetReading::dataset() const noexcept { return state_->data; }

const RecordFeed<ImuRecord>& DatasetReading::imu_feed() const noexcept { return state_->imu.feed; }

EventStream DatasetReading::events() const noexcept {
  return EventStream(state_->data, state_->imu.feed,
                     state_->wheel_writer != nullptr ? &state_->wheel.feed : nullptr);
}

const Dataset& DatasetReading::finish() {
  State& state = *state_;
  if (!state.finished) {
    state.imu.join();
    state.wheel.join();
    state.finished = true;
    if (state.imu.failure) {
      state.failure = state.imu.failure;
    } else if (state.wheel.failure) {
      state.failure = state.wheel.failure;
    } else {
      ValidationReport report;
      state.read.finish(report);
      if (!report.ok()) state.failure = std::make_exception_ptr(Error(std::move(report.errors)));
    }
  }
  if (state.failure) std::rethrow_exception(state.failure);
  return state.data;
}

ValidationReport validate_dataset(const std::string& directory, Dataset* dataset) {
  return validate_parts(directory, dataset, Parts::kAll);
}

Dataset read_dataset_site(const std::string& directory) {
  Dataset dataset;
  ValidationReport report = validate_parts(directory, &dataset, Parts::kSite);
  if (!report.ok()) throw Error(std::move(report.errors));
  return dataset;
}

Dataset read_dataset_inputs(const std::string& directory) {
  Dataset dataset;
  ValidationReport report = validate_parts(directory, &dataset, Parts::kInputs);
  if (!report.ok()) throw Error(std::move(report.errors));
  return dataset;
}

Dataset read_dataset(const std::string& directory) {
  Dataset dataset;
  ValidationReport report = validate_dataset(directory, &dataset);
  if (!report.ok()) throw Error(std::move(report.errors));
  return dataset;
}

}  // namespace tagnav::io
