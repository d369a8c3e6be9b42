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
///
/// A stream may also take the IMU records from a RecordFeed while imu.csv is still being
/// parsed (io::DatasetReading, `tagnav locate`): it then waits whenever the next IMU record is
/// not yet published and the feed is open, so the events and their order are exactly those of
/// the complete dataset. A feed whose producer reports broken input (RecordFeed::fail) ends
/// the stream early (a prefix of the complete stream): the dataset will be refused anyway.

#include <array>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <string_view>
#include <utility>

#include "tagnav/core/error.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/io/record_feed.hpp"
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
  /// `index` < the sensor's record count.
  EventRef(const Dataset& dataset, Sensor sensor, std::size_t index) noexcept;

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
        return std::forward<F>(f)(*static_cast<const ImuRecord*>(record_));
      case Sensor::kWheel:
        return std::forward<F>(f)(*static_cast<const WheelRecord*>(record_));
      case Sensor::kCompass:
        return std::forward<F>(f)(*static_cast<const CompassRecord*>(record_));
      case Sensor::kOdometry:
        return std::forward<F>(f)(*static_cast<const OdometryRecord*>(record_));
      case Sensor::kGnss:
        return std::forward<F>(f)(*static_cast<const GnssRecord*>(record_));
      case Sensor::kRange:
        return std::forward<F>(f)(*static_cast<const RangeRecord*>(record_));
      case Sensor::kRfid:
        break;
    }
    return std::forward<F>(f)(*static_cast<const RfidRecord*>(record_));
  }

  /// A copy as the value type the estimators consume (Estimator::process).
  [[nodiscard]] Event to_event() const;

  /// The same record (of the same sensor, at the same index).
  friend bool operator==(const EventRef& a, const EventRef& b) noexcept {
    return a.record_ == b.record_ && a.sensor_ == b.sensor_ && a.index_ == b.index_;
  }

 private:
  friend class EventStream;
  // The record itself, not its dataset: a stream over a RecordFeed hands out IMU records
  // whose vector the producer is still filling, which the consumer must not touch.
  EventRef(const void* record, Sensor sensor, std::size_t index) noexcept
      : record_(record), sensor_(sensor), index_(index) {}

  const void* record_;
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
  /// The records of `dataset` but its IMU records, which come from `imu` as they are
  /// published, and, when `wheel` is not null, its wheel records, from `wheel` (wheel.csv
  /// parsed on a thread of its own); `dataset.imu` (`dataset.wheel`) is not touched: it may be
  /// the vector the feed's producer is filling. Iterating waits while the next fed record is
  /// unpublished and its feed open; the events and their order are those of EventStream over
  /// the complete dataset (or a prefix of them once a feed failed). The feeds must outlive the
  /// stream and its iterators.
  EventStream(const Dataset& dataset, const RecordFeed<ImuRecord>& imu,
              const RecordFeed<WheelRecord>* wheel = nullptr) noexcept
      : dataset_(&dataset), imu_feed_(&imu), wheel_feed_(wheel) {}

  /// Input iterator yielding EventRef by value; O(kSensorCount) comparisons of cached head
  /// times per step. Over an open IMU feed, begin() and ++ may wait for the producer.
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
    Iterator(const Dataset* dataset, const RecordFeed<ImuRecord>* imu_feed,
             const RecordFeed<WheelRecord>* wheel_feed);
    [[nodiscard]] bool at_end() const noexcept { return dataset_ == nullptr || !has_current_; }
    void select();  // picks the head with the smallest (t, sensor)

    /// Reads sensor s's head time into head_t_ (after next_[s] moved); for a sensor of an
    /// open feed whose published records are all read, waits for more (or the end) first.
    void load_head(std::size_t s);
    // A sensor whose records may come from a feed (the IMU, the wheel).
    template <class Record>
    struct Fed {
      const RecordFeed<Record>* feed = nullptr;  // null: the records are dataset_'s
      const Record* records = nullptr;           // the records (of either source)
      bool open = false;                         // the feed may publish more
    };
    template <class Record>
    void refresh(Fed<Record>& fed, std::size_t s);
    [[nodiscard]] const void* record(std::size_t s, std::size_t index) const noexcept;

    const Dataset* dataset_ = nullptr;
    Fed<ImuRecord> imu_;
    Fed<WheelRecord> wheel_;
    bool failed_ = false;                           // a feed failed: the stream ends
    std::array<std::size_t, kSensorCount> next_{};  // next unread index per sensor
    std::array<std::size_t, kSensorCount> size_{};  // records per sensor
    // Time of each sensor's next unread record (valid while next_[s] < size_[s]): select()
    // compares these instead of looking every head up again per event.
    std::array<double, kSensorCount> head_t_{};
    std::array<const void*, kSensorCount> head_{};  // the record itself, for operator*
    Sensor current_ = Sensor::kImu;
    bool has_current_ = false;
  };

  [[nodiscard]] Iterator begin() const { return Iterator(dataset_, imu_feed_, wheel_feed_); }
  [[nodiscard]] Iterator end() const { return Iterator(); }
  /// Total number of events. Over a feed: with its records published so far, or, while the
  /// feed is open, its attached capacity when larger (an upper bound, for progress).
  [[nodiscard]] std::size_t size() const noexcept;
  /// Times [s] of the first and the last event (the earliest and the latest record, as each
  /// sensor vector is sorted), without walking the stream; {0, 0} when it is empty. Over a
  /// feed: of its records published so far.
  [[nodiscard]] std::pair<double, double> time_span() const noexcept;

 private:
  const Dataset* dataset_;
  const RecordFeed<ImuRecord>* imu_feed_ = nullptr;
  const RecordFeed<WheelRecord>* wheel_feed_ = nullptr;
};

/// Calls f(const XxxRecord&) for every event of the dataset in stream order (see above).
template <class F>
void for_each_event(const Dataset& dataset, F&& f) {
  for (const EventRef event : EventStream(dataset)) event.visit(f);
}

}  // namespace tagnav::io
