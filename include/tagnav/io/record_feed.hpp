#pragma once
/// \file
/// Records handed from the thread that parses them to a thread that consumes them while the
/// file is still being read: `tagnav locate` runs the estimator over imu.csv's records while
/// the rest of imu.csv is parsed on a second thread (io::DatasetReading, docs/performance.md
/// "Session 11"). One producer, one consumer.
///
/// The producer fills storage that never moves while the feed is open (a vector reserved for
/// every row the file can hold), and publishes how many records are complete; the consumer
/// reads records [0, published) through records(), never through the producer's container.
/// The count is one atomic word (release on publish, acquire on read), so every record the
/// producer wrote before publishing it is visible to the consumer that read the count. The
/// consumer blocks (a condition variable, not a spin) when it has read everything published
/// and the feed is still open. A producer that finds its input broken says so at once
/// (fail()), so that a consumer need not finish work whose result will be refused.

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <mutex>

namespace tagnav::io {

template <class Record>
class RecordFeed {
 public:
  /// What a consumer may read: records [0, count); `closed` when count is final; `failed`
  /// when the producer found its input broken (the records are still valid, but whatever is
  /// made of them will be refused).
  struct Available {
    std::size_t count = 0;
    bool closed = false;
    bool failed = false;
  };

  RecordFeed() = default;
  RecordFeed(const RecordFeed&) = delete;
  RecordFeed& operator=(const RecordFeed&) = delete;

  // ----- producer (one thread) -----

  /// The storage records are read from, holding room for `capacity` records, that stays put
  /// until close(); before the first publish(). A producer that never publishes a record
  /// need not call it.
  void attach(const Record* records, std::size_t capacity) noexcept {
    capacity_.store(capacity, std::memory_order_relaxed);
    records_.store(records, std::memory_order_release);
  }

  /// Records [0, count) are complete (count never decreases, and never exceeds the attached
  /// capacity). Wakes a waiting consumer.
  void publish(std::size_t count) { set((count << 2U) | failed_bit()); }

  /// The input is broken (the reader will refuse it); records may still be published. Wakes
  /// a waiting consumer.
  void fail() { set(state_.load(std::memory_order_relaxed) | kFailed); }

  /// No record after the first `count` (the final count); also when parsing failed, since a
  /// waiting consumer would otherwise wait forever. Call exactly once.
  void close(std::size_t count) { set((count << 2U) | failed_bit() | kClosed); }

  // ----- consumer (one thread) -----

  /// Published so far (acquire: the records themselves are visible).
  [[nodiscard]] Available available() const noexcept {
    return decode(state_.load(std::memory_order_acquire));
  }

  /// Blocks until more than `have` records are published, or the feed is closed or failed.
  [[nodiscard]] Available wait_beyond(std::size_t have) const {
    Available now = available();
    if (now.count > have || now.closed || now.failed) return now;
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [&] {
      now = available();
      return now.count > have || now.closed || now.failed;
    });
    return now;
  }

  /// The attached storage; read only after available() or wait_beyond() returned a count
  /// > 0 (null before attach()).
  [[nodiscard]] const Record* records() const noexcept {
    return records_.load(std::memory_order_acquire);
  }

  /// The attached capacity, an upper bound on the final count (0 before attach()).
  [[nodiscard]] std::size_t capacity() const noexcept {
    return capacity_.load(std::memory_order_relaxed);
  }

 private:
  static constexpr std::size_t kClosed = 1U;
  static constexpr std::size_t kFailed = 2U;

  static Available decode(std::size_t state) noexcept {
    return {state >> 2U, (state & kClosed) != 0, (state & kFailed) != 0};
  }
  // The producer's own earlier fail(), kept by later publications.
  [[nodiscard]] std::size_t failed_bit() const noexcept {
    return state_.load(std::memory_order_relaxed) & kFailed;
  }

  void set(std::size_t state) {
    state_.store(state, std::memory_order_release);
    // Taking the mutex between the store and the notification closes the gap in which a
    // consumer has found the old count under the mutex but is not waiting yet.
    { const std::lock_guard<std::mutex> lock(mutex_); }
    changed_.notify_one();
  }

  std::atomic<std::size_t> state_{0};  // count << 2 | failed | closed
  std::atomic<const Record*> records_{nullptr};
  std::atomic<std::size_t> capacity_{0};
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
};

}  // namespace tagnav::io
