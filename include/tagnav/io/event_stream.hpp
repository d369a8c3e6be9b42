#pragma once
/// \file
/// The measurements of a Dataset as one time-ordered stream: a k-way merge of the sorted
/// per-sensor vectors that yields references into the dataset (no record is copied).
///
/// Order: by timestamp; records with equal timestamps come in the fixed sensor order
/// imu < odometry < wheel < compass < gnss < range < rfid (propagate with the motion inputs
/// first, then apply measurements at that instant), and within one sensor in file order. The merge
/// is therefore stable and deterministic. Each sensor vector must be sorted by time (read_dataset
/// guarantees it).

#include <array>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <string_view>
#include <utility>

#include "tagnav/core/error.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/io/records.hpp"

namespace tagnav::io {

/// The sensors of the event stream, in tie-break order for equal timestamps.
enum class Sensor : std::uint8_t {
  kImu = 0,
  kOdometry = 1,
  kWheel = 2,
  kCompass = 3,
  kGnss = 4,
  kRange = 5,
  kRfid = 6
};
inline constexpr std::size_t kSensorCount = 7;

/// "imu", "odometry", "wheel", "compass", "gnss", "range", "rfid" (the stream line keywords).
[[nodiscard]] std::string_view to_string(Sensor sensor) noexcept;

/// A non-owning reference to one record of a Dataset. Valid while the dataset lives and its
/// vectors are not modified.
class EventRef {
 public:
  EventRef(const Dataset& dataset, Sensor sensor, std::size_t index) noexcept
      : dataset_(&dataset), sensor_(sensor), index_(index) {}

  [[nodiscard]] Sensor sensor() const noexcept { return sensor_; }
  /// Index of the record in its sensor's vector (= data row order of its file).
  [[nodiscard]] std::size_t index() const noexcept { return index_; }
  /// Timestamp [s].
  [[nodiscard]] double t() const noexcept;

  /// The record; TAGNAV_CHECK that sensor() matches.
  [[nodiscard]] const ImuRecord& imu() const;
  [[nodiscard]] const WheelRecord& wheel() const;
  [[nodiscard]] const CompassRecord& compass() const;
  [[nodiscard]] const RfidRecord& rfid() const;
  [[nodiscard]] const RangeRecord& range() const;
  [[nodiscard]] const GnssRecord& gnss() const;
  [[nodiscard]] const OdometryRecord& odometry() const;

  /// Calls f(const XxxRecord&) with the referenced record and returns its result.
  template <class F>
  decltype(auto) visit(F&& f) const {
    switch (sensor_) {
      case Sensor::kImu:
        return std::forward<F>(f)(dataset_->imu[index_]);
      case Sensor::kWheel:
        return std::forward<F>(f)(dataset_->wheel[index_]);
      case Sensor::kCompass:
        return std::forward<F>(f)(dataset_->compass[index_]);
      case Sensor::kOdometry:
        return std::forward<F>(f)(dataset_->odometry[index_]);
      case Sensor::kGnss:
        return std::forward<F>(f)(dataset_->gnss[index_]);
      case Sensor::kRange:
        return std::forward<F>(f)(dataset_->ranges[index_]);
      case Sensor::kRfid:
        break;
    }
    return std::forward<F>(f)(dataset_->rfid[index_]);
  }

  /// A copy as the value type the estimators consume (Estimator::process).
  [[nodiscard]] Event to_event() const;

  friend bool operator==(const EventRef& a, const EventRef& b) noexcept {
    return a.dataset_ == b.dataset_ && a.sensor_ == b.sensor_ && a.index_ == b.index_;
  }

 private:
  const Dataset* dataset_;
  Sensor sensor_;
  std::size_t index_;
};

/// Time-ordered view over the measurement vectors of a Dataset (ground
/// truth is not a measurement and is not included). The dataset must outlive the stream.
///
///   for (const io::EventRef event : io::EventStream(dataset)) estimator.process(event.to_event(),
///   out);
class EventStream {
 public:
  explicit EventStream(const Dataset& dataset) noexcept : dataset_(&dataset) {}

  /// Input iterator yielding EventRef by value; O(kSensorCount) comparisons of cached head
  /// times per step.
  class Iterator {
   public:
    using iterator_category = std::input_iterator_tag;
    using value_type = EventRef;
    using difference_type = std::ptrdiff_t;
    using pointer = void;
    using reference = EventRef;

    Iterator() = default;
    [[nodiscard]] EventRef operator*() const;
    Iterator& operator++();
    Iterator operator++(int) {
      Iterator before = *this;
      ++*this;
      return before;
    }
    /// Only end-ness and position are compared.
    friend bool operator==(const Iterator& a, const Iterator& b) noexcept {
      return a.at_end() == b.at_end() && (a.at_end() || a.next_ == b.next_);
    }

   private:
    friend class EventStream;
    explicit Iterator(const Dataset* dataset);
    [[nodiscard]] bool at_end() const noexcept { return dataset_ == nullptr || !has_current_; }
    void select();  // picks the head with the smallest (t, sensor)

    /// Reads sensor s's head time into head_t_ (after next_[s] moved).
    void load_head(std::size_t s);

    const Dataset* dataset_ = nullptr;
    std::array<std::size_t, kSensorCount> next_{};  // next unread index per sensor
    std::array<std::size_t, kSensorCount> size_{};  // records per sensor
    // Time of each sensor's next unread record (valid while next_[s] < size_[s]): select()
    // compares these instead of looking every head up again per event.
    std::array<double, kSensorCount> head_t_{};
    Sensor current_ = Sensor::kImu;
    bool has_current_ = false;
  };

  [[nodiscard]] Iterator begin() const { return Iterator(dataset_); }
  [[nodiscard]] Iterator end() const { return Iterator(); }
  /// Total number of events.
  [[nodiscard]] std::size_t size() const noexcept;
  /// Times [s] of the first and the last event (the earliest and the latest record, as each
  /// sensor vector is sorted), without walking the stream; {0, 0} when it is empty.
  [[nodiscard]] std::pair<double, double> time_span() const noexcept;

 private:
  const Dataset* dataset_;
};

/// Calls f(const XxxRecord&) for every event of the dataset in stream order (see above).
template <class F>
void for_each_event(const Dataset& dataset, F&& f) {
  for (const EventRef event : EventStream(dataset)) event.visit(f);
}

}  // namespace tagnav::io
