// Dataset parsing throughput (SPEC §6 "dataset parsing MB/s"): read_dataset on a directory
// holding a generated ~100 MB imu.csv, bytes processed = size of imu.csv. Two number styles:
// the writer's shortest round-trip doubles of noisy values (~17 significant digits, what the
// simulator emits) and 6-decimal fixed values (what loggers typically print).
// Run: build/h-io-rel/bench/tagnav_bench --benchmark_filter=ReadImuCsv

#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

#include <unistd.h>

#include "tagnav/io/dataset_io.hpp"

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

void read_imu(benchmark::State& state, const GeneratedDataset& data) {
  std::size_t records = 0;
  for (auto _ : state) {
    const tagnav::io::Dataset dataset = tagnav::io::read_dataset(data.dir());
    records = dataset.imu.size();
    benchmark::DoNotOptimize(records);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * data.bytes()));
  state.counters["rows"] = static_cast<double>(records);
  state.counters["file_MB"] = static_cast<double>(data.bytes()) / 1e6;
}

void BM_ReadImuCsv_Shortest(benchmark::State& state) {
  static const GeneratedDataset data(true);
  read_imu(state, data);
}
void BM_ReadImuCsv_Fixed6(benchmark::State& state) {
  static const GeneratedDataset data(false);
  read_imu(state, data);
}

}  // namespace

BENCHMARK(BM_ReadImuCsv_Shortest)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
BENCHMARK(BM_ReadImuCsv_Fixed6)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
