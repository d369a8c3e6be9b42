// Dataset parsing throughput (SPEC §6 "dataset parsing MB/s", issue 17 item 3):
// - BM_ReadImuCsv_*: read_dataset on a directory holding a generated ~100 MB imu.csv, bytes
//   processed = size of imu.csv. Two number styles: the writer's shortest round-trip doubles
//   of noisy values (~17 significant digits, what the simulator emits) and 6-decimal fixed
//   values (what loggers typically print).
// - BM_ReadHourDrive: read_dataset of the 1-hour drive of bench/locate_bench.cpp (directory
//   TAGNAV_LOCATE_BENCH_DATASET, written by BM_LocateHourDrive or `tagnav simulate`), bytes
//   processed = every file of the directory.
// - BM_ParseNumbers_*: the number conversion alone (text::scan_double, i.e. std::from_chars
//   where the field stands) over the same two styles: the floor under the figures above.
// Counters: cpu_MB/s = bytes per second of process CPU time (user + system of all threads:
// read_dataset parses imu.csv on a second thread, which the benchmark's own CPU time, taken
// on the main thread only, would not count) — the "per core" figure of issue 17.
// Run: build/<dir>/bench/tagnav_bench --benchmark_filter='ReadImuCsv|ReadHourDrive|ParseNumbers'
#include <benchmark/benchmark.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <unistd.h>

#include "tagnav/io/dataset_io.hpp"
#include "tagnav/io/text_fields.hpp"

namespace {

constexpr std::size_t kTargetBytes = std::size_t{100} << 20;  // ~100 MB, as SPEC §6 asks

// A temporary dataset directory, generated once per style and removed at exit.
class GeneratedDataset {
 public:
  explicit GeneratedDataset(bool shortest_doubles) {
    dir_ =
        std::filesystem::temp_directory_path() / ("tagnav_io_bench_" + std::to_string(::getpid()) +
                                                  (shortest_doubles ? "_shortest" : "_fixed6"));
    std::filesystem::create_directories(dir_);
    std::mt19937_64 rng(42);  // fixed seed: the same file every run
    std::normal_distribution<double> noise(0.0, 1.0);
    if (shortest_doubles) {
      tagnav::io::Dataset dataset;
      dataset.meta.imu = {true, 100.0, 0.1};
      // ~115 bytes per row in shortest repr; sized to reach kTargetBytes.
      const std::size_t rows = kTargetBytes / 115;
      dataset.imu.reserve(rows);
      for (std::size_t i = 0; i < rows; ++i) {
        dataset.imu.push_back(
            {0.01 * static_cast<double>(i),
             Eigen::Vector3d(0.1 * noise(rng), 0.1 * noise(rng), 9.80665 + 0.1 * noise(rng)),
             Eigen::Vector3d(0.003 * noise(rng), 0.003 * noise(rng), 0.05 * noise(rng))});
      }
      tagnav::io::write_dataset(dataset, dir_.string());
    } else {
      std::FILE* yaml = std::fopen((dir_ / "dataset.yaml").c_str(), "wb");
      std::fputs("format_version: 1\n", yaml);
      std::fclose(yaml);
      std::FILE* imu = std::fopen((dir_ / "imu.csv").c_str(), "wb");
      std::fputs("t,ax,ay,az,gx,gy,gz\n", imu);
      std::size_t written = 0;
      for (std::size_t i = 0; written < kTargetBytes; ++i) {
        const int n =
            std::fprintf(imu, "%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n", 0.01 * static_cast<double>(i),
                         0.1 * noise(rng), 0.1 * noise(rng), 9.80665 + 0.1 * noise(rng),
                         0.003 * noise(rng), 0.003 * noise(rng), 0.05 * noise(rng));
        written += static_cast<std::size_t>(n);
      }
      std::fclose(imu);
    }
    bytes_ = std::filesystem::file_size(dir_ / "imu.csv");
  }
  ~GeneratedDataset() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  GeneratedDataset(const GeneratedDataset&) = delete;
  GeneratedDataset& operator=(const GeneratedDataset&) = delete;

  [[nodiscard]] std::string dir() const { return dir_.string(); }
  [[nodiscard]] std::size_t bytes() const { return bytes_; }

 private:
  std::filesystem::path dir_;
  std::size_t bytes_ = 0;
};

// CPU time of the whole process (every thread), in seconds.
double process_cpu_s() {
  timespec now{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &now);
  return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

void read_directory(benchmark::State& state, const std::string& directory, std::size_t bytes) {
  std::size_t records = 0;
  const double cpu_start = process_cpu_s();
  for (auto _ : state) {
    const tagnav::io::Dataset dataset = tagnav::io::read_dataset(directory);
    records = dataset.imu.size() + dataset.wheel.size() + dataset.compass.size() +
              dataset.rfid.size() + dataset.groundtruth.size();
    benchmark::DoNotOptimize(records);
  }
  const double cpu_s = process_cpu_s() - cpu_start;
  const double total_bytes = static_cast<double>(state.iterations()) * static_cast<double>(bytes);
  state.SetBytesProcessed(static_cast<std::int64_t>(total_bytes));
  state.counters["rows"] = static_cast<double>(records);
  state.counters["file_MB"] = static_cast<double>(bytes) / 1e6;
  state.counters["cpu_MB/s"] = cpu_s > 0.0 ? total_bytes / 1e6 / cpu_s : 0.0;
}

void read_imu(benchmark::State& state, const GeneratedDataset& data) {
  read_directory(state, data.dir(), data.bytes());
}

void BM_ReadImuCsv_Shortest(benchmark::State& state) {
  static const GeneratedDataset data(true);
  read_imu(state, data);
}
void BM_ReadImuCsv_Fixed6(benchmark::State& state) {
  static const GeneratedDataset data(false);
  read_imu(state, data);
}

void BM_ReadHourDrive(benchmark::State& state) {
  const char* given = std::getenv("TAGNAV_LOCATE_BENCH_DATASET");
  const std::filesystem::path directory = given != nullptr ? given : "";
  std::error_code ec;
  if (directory.empty() || !std::filesystem::exists(directory / "dataset.yaml", ec)) {
    state.SkipWithError(
        "set TAGNAV_LOCATE_BENCH_DATASET to the 1-hour drive (written by BM_LocateHourDrive)");
    return;
  }
  std::size_t bytes = 0;
  for (const auto& entry : std::filesystem::directory_iterator(directory)) {
    if (entry.is_regular_file()) bytes += entry.file_size();
  }
  read_directory(state, directory.string(), bytes);
}

// Comma-separated numbers in one buffer, as in a CSV row without the row machinery.
std::string number_text(bool shortest_doubles, std::size_t count) {
  std::mt19937_64 rng(7);  // fixed seed
  std::normal_distribution<double> noise(0.0, 1.0);
  std::string text;
  for (std::size_t i = 0; i < count; ++i) {
    const double value = 0.1 * noise(rng);
    if (shortest_doubles) {
      tagnav::io::text::append_double(text, value);
    } else {
      std::array<char, 32> buffer{};
      const int n = std::snprintf(buffer.data(), buffer.size(), "%.6f", value);
      text.append(buffer.data(), static_cast<std::size_t>(n));
    }
    text += ',';
  }
  return text;
}

void parse_numbers(benchmark::State& state, const std::string& text) {
  for (auto _ : state) {
    double sum = 0.0;
    const char* p = text.data();
    const char* const end = p + text.size();
    while (p < end) {
      double value = 0.0;
      const char* number_end = tagnav::io::text::scan_double(p, end, ',', value);
      if (number_end == nullptr) {
        state.SkipWithError("a generated number did not scan");
        return;
      }
      sum += value;
      p = number_end + 1;
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * text.size()));
}

void BM_ParseNumbers_Shortest(benchmark::State& state) {
  static const std::string text = number_text(true, 1'000'000);
  parse_numbers(state, text);
}
void BM_ParseNumbers_Fixed6(benchmark::State& state) {
  static const std::string text = number_text(false, 1'000'000);
  parse_numbers(state, text);
}

}  // namespace

BENCHMARK(BM_ReadImuCsv_Shortest)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
BENCHMARK(BM_ReadImuCsv_Fixed6)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
BENCHMARK(BM_ReadHourDrive)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
BENCHMARK(BM_ParseNumbers_Shortest)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ParseNumbers_Fixed6)->Unit(benchmark::kMillisecond);
