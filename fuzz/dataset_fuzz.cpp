// libFuzzer target: the dataset validator (dataset.yaml reader, every CSV reader, the
// plausibility limits). The input replaces one file of a valid dataset: when it starts with
// "<file name>\n" that file, otherwise file number (first byte mod 7) with the whole input.
// Invariant: validate_dataset never throws and never crashes, whatever the bytes.
#include <unistd.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <string_view>

#include "tagnav/io/dataset_io.hpp"

namespace {

constexpr std::array<const char*, 7> kFiles{"dataset.yaml",   "tags.csv",  "rfid.csv",
                                            "imu.csv",        "wheel.csv", "compass.csv",
                                            "groundtruth.csv"};

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_file(const std::filesystem::path& path, std::string_view text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
}

// A scratch copy of tests/data/valid_small (TAGNAV_SOURCE_DIR is a compile definition).
struct Scratch {
  std::filesystem::path dir;
  std::array<std::string, kFiles.size()> original;
  Scratch() {
    const std::filesystem::path base = std::filesystem::exists("/dev/shm")
                                           ? std::filesystem::path("/dev/shm")
                                           : std::filesystem::temp_directory_path();
    dir = base / ("tagnav_fuzz_dataset_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    const std::filesystem::path source =
        std::filesystem::path(TAGNAV_SOURCE_DIR) / "tests" / "data" / "valid_small";
    for (std::size_t i = 0; i < kFiles.size(); ++i) {
      original[i] = read_file(source / kFiles[i]);
      write_file(dir / kFiles[i], original[i]);
    }
  }
  ~Scratch() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Scratch scratch;
  std::string_view text(reinterpret_cast<const char*>(data), size);
  std::size_t file = size > 0 ? data[0] % kFiles.size() : 0;
  for (std::size_t i = 0; i < kFiles.size(); ++i) {
    const std::string prefix = std::string(kFiles[i]) + "\n";
    if (text.substr(0, prefix.size()) == prefix) {
      file = i;
      text.remove_prefix(prefix.size());
      break;
    }
  }
  write_file(scratch.dir / kFiles[file], text);
  tagnav::io::Dataset dataset;
  const tagnav::io::ValidationReport report =
      tagnav::io::validate_dataset(scratch.dir.string(), &dataset);
  (void)report;
  write_file(scratch.dir / kFiles[file], scratch.original[file]);
  return 0;
}
