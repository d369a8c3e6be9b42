#pragma once
// A scratch copy of tests/data/valid_small (in /dev/shm where it exists) in which a fuzz input
// replaces one file, for the targets that read a dataset directory (dataset_fuzz.cpp,
// locate_fuzz.cpp). TAGNAV_SOURCE_DIR is a compile definition (fuzz/CMakeLists.txt).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace tagnav::fuzz {

class ScratchDataset {
 public:
  /// Copies `files` of valid_small into a directory of its own (`name` and the process id).
  ScratchDataset(const std::string& name, std::vector<std::string> files)
      : files_(std::move(files)) {
    const std::filesystem::path base = std::filesystem::exists("/dev/shm")
                                           ? std::filesystem::path("/dev/shm")
                                           : std::filesystem::temp_directory_path();
    dir_ = base / ("tagnav_fuzz_" + name + "_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    const std::filesystem::path source =
        std::filesystem::path(TAGNAV_SOURCE_DIR) / "tests" / "data" / "valid_small";
    for (const auto& file : files_) {
      original_.push_back(read(source / file));
      write(dir_ / file, original_.back());
    }
  }
  ~ScratchDataset() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  ScratchDataset(const ScratchDataset&) = delete;
  ScratchDataset& operator=(const ScratchDataset&) = delete;

  [[nodiscard]] std::string directory() const { return dir_.string(); }

  /// Writes `text` over one file: the one it names when it starts with "<file name>\n" (that
  /// line removed), else file number `selector` mod the file count, the whole text.
  void replace(std::string_view text, std::uint8_t selector) {
    replaced_ = selector % files_.size();
    for (std::size_t i = 0; i < files_.size(); ++i) {
      const std::string prefix = files_[i] + "\n";
      if (text.substr(0, prefix.size()) == prefix) {
        replaced_ = i;
        text.remove_prefix(prefix.size());
        break;
      }
    }
    write(dir_ / files_[replaced_], text);
  }
  /// Puts the replaced file back.
  void restore() { write(dir_ / files_[replaced_], original_[replaced_]); }

 private:
  static std::string read(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  static void write(const std::filesystem::path& path, std::string_view text) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
  }

  std::vector<std::string> files_;
  std::vector<std::string> original_;
  std::filesystem::path dir_;
  std::size_t replaced_ = 0;
};

}  // namespace tagnav::fuzz
