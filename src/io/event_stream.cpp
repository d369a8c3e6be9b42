#include "tagnav/io/event_stream.hpp"

#include <algorithm>
#include <limits>
#include <utility>
#include <vector>

namespace tagnav::io {

namespace {
std::size_t sensor_size(const Dataset& dataset, Sensor sensor) noexcept {
  switch (sensor) {
    case Sensor::kImu:
      return dataset.imu.size();
    case Sensor::kWheel:
      return dataset.wheel.size();
    case Sensor::kCompass:
      return dataset.compass.size();
    case Sensor::kOdometry:
      return dataset.odometry.size();
    case Sensor::kGnss:
      return dataset.gnss.size();
    case Sensor::kRange:
      return dataset.ranges.size();
    case Sensor::kRfid:
      break;
  }
  return dataset.rfid.size();
}

// The address of record `index` of one sensor's vector; null when out of range.
template <class Record>
const void* record_at(const std::vector<Record>& records, std::size_t index) noexcept {
  return index < records.size() ? &records[index] : nullptr;
}

const void* sensor_record(const Dataset& dataset, Sensor sensor, std::size_t index) noexcept {
  switch (sensor) {
    case Sensor::kImu:
      return record_at(dataset.imu, index);
    case Sensor::kWheel:
      return record_at(dataset.wheel, index);
    case Sensor::kCompass:
      return record_at(dataset.compass, index);
    case Sensor::kOdometry:
      return record_at(dataset.odometry, index);
    case Sensor::kGnss:
      return record_at(dataset.gnss, index);
    case Sensor::kRange:
      return record_at(dataset.ranges, index);
    case Sensor::kRfid:
      break;
  }
  return record_at(dataset.rfid, index);
}

// Every record type is a struct whose time is its member `t`.
double record_time(const void* record, Sensor sensor) noexcept {
  switch (sensor) {
    case Sensor::kImu:
      return static_cast<const ImuRecord*>(record)->t;
    case Sensor::kWheel:
      return static_cast<const WheelRecord*>(record)->t;
    case Sensor::kCompass:
      return static_cast<const CompassRecord*>(record)->t;
    case Sensor::kOdometry:
      return static_cast<const OdometryRecord*>(record)->t;
    case Sensor::kGnss:
      return static_cast<const GnssRecord*>(record)->t;
    case Sensor::kRange:
      return static_cast<const RangeRecord*>(record)->t;
    case Sensor::kRfid:
      break;
  }
  return static_cast<const RfidRecord*>(record)->t;
}

void check_sensor(Sensor actual, Sensor wanted) {
  TAGNAV_CHECK(actual == wanted, "EventRef holds a " + std::string(to_string(actual)) +
                                     " record, not " + std::string(to_string(wanted)));
}
}  // namespace

std::string_view to_string(Sensor sensor) noexcept {
  switch (sensor) {
    case Sensor::kImu:
      return "imu";
    case Sensor::kWheel:
      return "wheel";
    case Sensor::kCompass:
      return "compass";
    case Sensor::kOdometry:
      return "odometry";
    case Sensor::kGnss:
      return "gnss";
    case Sensor::kRange:
      return "range";
    case Sensor::kRfid:
      break;
  }
  return "rfid";
}

EventRef::EventRef(const Dataset& dataset, Sensor sensor, std::size_t index) noexcept
    : record_(sensor_record(dataset, sensor, index)), sensor_(sensor), index_(index) {}

double EventRef::t() const noexcept { return record_time(record_, sensor_); }

const ImuRecord& EventRef::imu() const {
  check_sensor(sensor_, Sensor::kImu);
  return *static_cast<const ImuRecord*>(record_);
}
const WheelRecord& EventRef::wheel() const {
  check_sensor(sensor_, Sensor::kWheel);
  return *static_cast<const WheelRecord*>(record_);
}
const CompassRecord& EventRef::compass() const {
  check_sensor(sensor_, Sensor::kCompass);
  return *static_cast<const CompassRecord*>(record_);
}
const RfidRecord& EventRef::rfid() const {
  check_sensor(sensor_, Sensor::kRfid);
  return *static_cast<const RfidRecord*>(record_);
}

const RangeRecord& EventRef::range() const {
  check_sensor(sensor_, Sensor::kRange);
  return *static_cast<const RangeRecord*>(record_);
}

const GnssRecord& EventRef::gnss() const {
  check_sensor(sensor_, Sensor::kGnss);
  return *static_cast<const GnssRecord*>(record_);
}

const OdometryRecord& EventRef::odometry() const {
  check_sensor(sensor_, Sensor::kOdometry);
  return *static_cast<const OdometryRecord*>(record_);
}

Event EventRef::to_event() const {
  return visit([](const auto& record) { return Event(record); });
}

EventStream::Iterator::Iterator(const Dataset* dataset, const RecordFeed<ImuRecord>* imu_feed,
                                const RecordFeed<WheelRecord>* wheel_feed)
    : dataset_(dataset) {
  static_assert(static_cast<std::size_t>(Sensor::kImu) == 0);
  constexpr auto kWheel = static_cast<std::size_t>(Sensor::kWheel);
  // A fed sensor's vector is not looked at (not even its size): the producer may be filling
  // it; its size comes from the feed (load_head).
  imu_.feed = imu_feed;
  imu_.open = imu_feed != nullptr;
  if (imu_feed == nullptr) imu_.records = dataset_->imu.data();
  wheel_.feed = wheel_feed;
  wheel_.open = wheel_feed != nullptr;
  if (wheel_feed == nullptr) wheel_.records = dataset_->wheel.data();
  for (std::size_t s = 0; s < kSensorCount; ++s) {
    const bool fed = (s == 0 && imu_feed != nullptr) || (s == kWheel && wheel_feed != nullptr);
    if (!fed) size_[s] = sensor_size(*dataset_, static_cast<Sensor>(s));
  }
  for (std::size_t s = 0; s < kSensorCount; ++s) load_head(s);
  select();
}

const void* EventStream::Iterator::record(std::size_t s, std::size_t index) const noexcept {
  switch (static_cast<Sensor>(s)) {
    case Sensor::kImu:
      return imu_.records + index;
    case Sensor::kWheel:
      return wheel_.records + index;
    case Sensor::kCompass:
      return &dataset_->compass[index];
    case Sensor::kOdometry:
      return &dataset_->odometry[index];
    case Sensor::kGnss:
      return &dataset_->gnss[index];
    case Sensor::kRange:
      return &dataset_->ranges[index];
    case Sensor::kRfid:
      break;
  }
  return &dataset_->rfid[index];
}

template <class Record>
void EventStream::Iterator::refresh(Fed<Record>& fed, std::size_t s) {
  // The next fed record's time decides the merge (it may come before every other head), so
  // nothing is emitted until it is published or the feed says there is none. Between waits
  // the published count is only read (one atomic load per record), which also notices a
  // failed feed while the consumer is behind the producer.
  const typename RecordFeed<Record>::Available now =
      next_[s] >= size_[s] && fed.open ? fed.feed->wait_beyond(next_[s]) : fed.feed->available();
  size_[s] = now.count;
  fed.open = !now.closed;
  failed_ = failed_ || now.failed;
  if (now.count > 0) fed.records = fed.feed->records();
}

void EventStream::Iterator::load_head(std::size_t s) {
  if (s == 0 && imu_.feed != nullptr) refresh(imu_, s);
  if (s == static_cast<std::size_t>(Sensor::kWheel) && wheel_.feed != nullptr) refresh(wheel_, s);
  if (next_[s] < size_[s]) {
    head_[s] = record(s, next_[s]);
    head_t_[s] = record_time(head_[s], static_cast<Sensor>(s));
  }
}

void EventStream::Iterator::select() {
  has_current_ = false;
  if (failed_) return;  // the end: the dataset will be refused
  double best_t = 0.0;
  for (std::size_t s = 0; s < kSensorCount; ++s) {
    if (next_[s] >= size_[s]) continue;
    const double t = head_t_[s];
    // Strict '<': on equal times the earlier sensor in enum order wins (documented order).
    // A NaN time never wins a comparison but is still emitted once the others run out, so
    // the merge always terminates and emits every record.
    if (!has_current_ || t < best_t) {
      has_current_ = true;
      best_t = t;
      current_ = static_cast<Sensor>(s);
    }
  }
}

EventRef EventStream::Iterator::operator*() const {
  TAGNAV_CHECK(!at_end(), "dereferencing the end of an EventStream");
  const auto s = static_cast<std::size_t>(current_);
  return EventRef(head_[s], current_, next_[s]);
}

EventStream::Iterator& EventStream::Iterator::operator++() {
  TAGNAV_CHECK(!at_end(), "incrementing the end of an EventStream");
  const auto s = static_cast<std::size_t>(current_);
  ++next_[s];
  load_head(s);
  select();
  return *this;
}

namespace {
// The records of a sensor a stream sees: the dataset's, or those its feed has published so far.
template <class Record>
std::pair<const Record*, std::size_t> stream_records(const std::vector<Record>& records,
                                                     const RecordFeed<Record>* feed) noexcept {
  if (feed == nullptr) return {records.data(), records.size()};
  const std::size_t count = feed->available().count;
  return {count > 0 ? feed->records() : nullptr, count};
}

// Their count for size(): while the feed is open, its capacity when larger.
template <class Record>
std::size_t stream_size(const std::vector<Record>& records,
                        const RecordFeed<Record>* feed) noexcept {
  std::size_t count = stream_records(records, feed).second;
  if (feed != nullptr && !feed->available().closed) count = std::max(count, feed->capacity());
  return count;
}
}  // namespace

std::size_t EventStream::size() const noexcept {
  return stream_size(dataset_->imu, imu_feed_) + stream_size(dataset_->wheel, wheel_feed_) +
         dataset_->compass.size() + dataset_->rfid.size() + dataset_->ranges.size() +
         dataset_->gnss.size() + dataset_->odometry.size();
}

std::pair<double, double> EventStream::time_span() const noexcept {
  double first = std::numeric_limits<double>::infinity();
  double last = -std::numeric_limits<double>::infinity();
  const auto widen_by = [&](double front, double back) {
    first = std::min(first, front);
    last = std::max(last, back);
  };
  const auto widen = [&](const auto& records) {
    if (!records.empty()) widen_by(records.front().t, records.back().t);
  };
  const auto [imu, imu_count] = stream_records(dataset_->imu, imu_feed_);
  if (imu_count > 0) widen_by(imu[0].t, imu[imu_count - 1].t);
  const auto [wheel, wheel_count] = stream_records(dataset_->wheel, wheel_feed_);
  if (wheel_count > 0) widen_by(wheel[0].t, wheel[wheel_count - 1].t);
  widen(dataset_->compass);
  widen(dataset_->rfid);
  widen(dataset_->ranges);
  widen(dataset_->gnss);
  widen(dataset_->odometry);
  if (first > last) return {0.0, 0.0};
  return {first, last};
}

}  // namespace tagnav::io
