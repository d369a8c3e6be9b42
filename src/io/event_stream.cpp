#include "tagnav/io/event_stream.hpp"

#include <algorithm>
#include <limits>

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

double sensor_time(const Dataset& dataset, Sensor sensor, std::size_t index) noexcept {
  switch (sensor) {
    case Sensor::kImu:
      return dataset.imu[index].t;
    case Sensor::kWheel:
      return dataset.wheel[index].t;
    case Sensor::kCompass:
      return dataset.compass[index].t;
    case Sensor::kOdometry:
      return dataset.odometry[index].t;
    case Sensor::kGnss:
      return dataset.gnss[index].t;
    case Sensor::kRange:
      return dataset.ranges[index].t;
    case Sensor::kRfid:
      break;
  }
  return dataset.rfid[index].t;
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

double EventRef::t() const noexcept { return sensor_time(*dataset_, sensor_, index_); }

const ImuRecord& EventRef::imu() const {
  check_sensor(sensor_, Sensor::kImu);
  return dataset_->imu[index_];
}
const WheelRecord& EventRef::wheel() const {
  check_sensor(sensor_, Sensor::kWheel);
  return dataset_->wheel[index_];
}
const CompassRecord& EventRef::compass() const {
  check_sensor(sensor_, Sensor::kCompass);
  return dataset_->compass[index_];
}
const RfidRecord& EventRef::rfid() const {
  check_sensor(sensor_, Sensor::kRfid);
  return dataset_->rfid[index_];
}

const RangeRecord& EventRef::range() const {
  check_sensor(sensor_, Sensor::kRange);
  return dataset_->ranges[index_];
}

const GnssRecord& EventRef::gnss() const {
  check_sensor(sensor_, Sensor::kGnss);
  return dataset_->gnss[index_];
}

const OdometryRecord& EventRef::odometry() const {
  check_sensor(sensor_, Sensor::kOdometry);
  return dataset_->odometry[index_];
}

Event EventRef::to_event() const {
  return visit([](const auto& record) { return Event(record); });
}

EventStream::Iterator::Iterator(const Dataset* dataset) : dataset_(dataset) {
  for (std::size_t s = 0; s < kSensorCount; ++s) {
    size_[s] = sensor_size(*dataset_, static_cast<Sensor>(s));
    load_head(s);
  }
  select();
}

void EventStream::Iterator::load_head(std::size_t s) {
  if (next_[s] < size_[s]) head_t_[s] = sensor_time(*dataset_, static_cast<Sensor>(s), next_[s]);
}

void EventStream::Iterator::select() {
  has_current_ = false;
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
  return EventRef(*dataset_, current_, next_[static_cast<std::size_t>(current_)]);
}

EventStream::Iterator& EventStream::Iterator::operator++() {
  TAGNAV_CHECK(!at_end(), "incrementing the end of an EventStream");
  const auto s = static_cast<std::size_t>(current_);
  ++next_[s];
  load_head(s);
  select();
  return *this;
}

std::size_t EventStream::size() const noexcept {
  return dataset_->imu.size() + dataset_->wheel.size() + dataset_->compass.size() +
         dataset_->rfid.size() + dataset_->ranges.size() + dataset_->gnss.size() +
         dataset_->odometry.size();
}

std::pair<double, double> EventStream::time_span() const noexcept {
  double first = std::numeric_limits<double>::infinity();
  double last = -std::numeric_limits<double>::infinity();
  const auto widen = [&](const auto& records) {
    if (records.empty()) return;
    first = std::min(first, records.front().t);
    last = std::max(last, records.back().t);
  };
  widen(dataset_->imu);
  widen(dataset_->wheel);
  widen(dataset_->compass);
  widen(dataset_->rfid);
  widen(dataset_->ranges);
  widen(dataset_->gnss);
  widen(dataset_->odometry);
  if (first > last) return {0.0, 0.0};
  return {first, last};
}

}  // namespace tagnav::io
