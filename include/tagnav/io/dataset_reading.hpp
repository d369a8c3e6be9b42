#pragma once
/// \file
/// read_dataset_inputs in two steps, so that a caller can consume imu.csv's records while the
/// file is still being parsed (`tagnav locate`: the estimator runs beside the parsing of the
/// largest file, docs/performance.md "Session 11").

#include <cstddef>
#include <memory>
#include <string>

#include "tagnav/io/dataset.hpp"
#include "tagnav/io/event_stream.hpp"
#include "tagnav/io/record_feed.hpp"
#include "tagnav/io/records.hpp"

namespace tagnav::io {

/// Options of DatasetReading; the defaults are what `tagnav locate` uses.
struct DatasetReadingOptions {
  /// imu.csv of at least this many bytes is parsed on a second thread while the caller
  /// goes on; a smaller one is parsed before the constructor returns (below ~1 MB a thread
  /// costs more than it saves). 0: always on the second thread (tests).
  std::size_t imu_thread_min_bytes = std::size_t{1} << 20;
  /// IMU rows parsed between two publications of the row count, >= 1 (1: every row). At
  /// 1024 a publication is ~0.3 ms of parsing: the consumer waits rarely and never long.
  std::size_t publish_rows = 1024;
  /// wheel.csv of at least this many bytes is parsed off the calling thread too (its rows
  /// published as imu.csv's, every publish_rows), so that the estimation does not wait for
  /// it: the 1-hour drive's 9.2 MB took ~40 ms of the main thread before the first event
  /// (docs/performance.md "Session 13"). 0: always (tests).
  std::size_t wheel_thread_min_bytes = std::size_t{1} << 20;
  /// ... on a thread of its own where the machine runs at least this many threads at once
  /// (std::thread::hardware_concurrency); otherwise, when imu.csv has its thread, in turn
  /// with imu.csv on that thread (by time: the wheel rows up to the last IMU row's time, then
  /// the IMU rows a second further), else on the calling thread. With two cores a third
  /// thread shared them with the estimation, which lost what it gained (measured on the
  /// 2-core VM: the first event 31 ms earlier, the estimation 17–30 ms slower); in turn, the
  /// first event is ~40 ms earlier for 25–35 ms more estimation, a net gain of 3–20 ms
  /// (docs/performance.md "Session 14"). 0: any machine.
  unsigned wheel_thread_min_cores = 3;

  /// Throws tagnav::Error when publish_rows is 0.
  void validate() const;
};

/// Reads a dataset directory as read_dataset_inputs does (dataset.yaml, tags.csv and the
/// sensor files, not groundtruth.csv), with the same checks, the same records and exactly
/// the same report, but returns before imu.csv is parsed: the constructor reads
/// dataset.yaml, tags.csv and every other sensor file on the calling thread while a second
/// thread parses imu.csv into storage reserved for every line of the file (it never moves)
/// and publishes its row count (io::RecordFeed). events() is then the dataset's event stream,
/// which waits for IMU rows not yet parsed; finish() joins the thread and throws when any
/// file had an error. A caller that must not act on a broken dataset (write estimates)
/// does so only after finish() returned. A large wheel.csv (DatasetReadingOptions::
/// wheel_thread_min_bytes) is parsed and published the same way, on a third thread or in
/// turn with imu.csv on the second.
class DatasetReading {
 public:
  /// Reads all but imu.csv (see above). Throws only what read_dataset_inputs throws besides
  /// the dataset's own errors (e.g. std::bad_alloc); those errors come from finish().
  explicit DatasetReading(const std::string& directory, const DatasetReadingOptions& options = {});
  /// Waits for the IMU (and wheel) thread.
  ~DatasetReading();
  DatasetReading(const DatasetReading&) = delete;
  DatasetReading& operator=(const DatasetReading&) = delete;
  /// A moved-from reading may only be destroyed or assigned to.
  DatasetReading(DatasetReading&&) noexcept;
  DatasetReading& operator=(DatasetReading&&) noexcept;

  /// An error already found (dataset.yaml, tags.csv, a sensor file other than imu.csv and a
  /// wheel.csv read off the calling thread, or those when they were parsed in the
  /// constructor): finish() will throw.
  [[nodiscard]] bool failed_so_far() const noexcept;

  /// The dataset as read so far: meta, tags and every sensor vector complete except `imu`
  /// and, when read off the calling thread, `wheel`, which must not be touched before finish()
  /// returned (read them through events() or imu_feed()). The object stays at this address while
  /// the reading lives.
  [[nodiscard]] const Dataset& dataset() const noexcept;
  /// imu.csv's records as the second thread publishes them (closed when done).
  [[nodiscard]] const RecordFeed<ImuRecord>& imu_feed() const noexcept;
  /// EventStream(dataset(), imu_feed(), the wheel's feed when read off the calling thread): every
  /// event of the dataset in stream order, waiting for the IMU (and wheel) rows as they are parsed.
  /// Valid while the reading lives.
  [[nodiscard]] EventStream events() const noexcept;

  /// Waits for imu.csv (and wheel.csv); throws tagnav::Error with read_dataset_inputs' issues
  /// when any file has an error (or rethrows a reading thread's exception), otherwise the complete
  /// dataset (the object dataset() refers to). Later calls return (or throw) the same.
  const Dataset& finish();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace tagnav::io
