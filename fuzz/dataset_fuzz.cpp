// libFuzzer target: the dataset validator (dataset.yaml reader, every CSV reader, the
// plausibility limits). The input replaces one file of a valid dataset: when it starts with
// "<file name>\n" that file, otherwise file number (first byte mod 7) with the whole input.
// Invariant: validate_dataset never throws and never crashes, whatever the bytes.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "scratch_dataset.hpp"
#include "tagnav/io/dataset_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static tagnav::fuzz::ScratchDataset scratch(
      "dataset", {"dataset.yaml", "tags.csv", "rfid.csv", "imu.csv", "wheel.csv", "compass.csv",
                  "groundtruth.csv"});
  scratch.replace(std::string_view(reinterpret_cast<const char*>(data), size),
                  size > 0 ? data[0] : 0);
  tagnav::io::Dataset dataset;
  const tagnav::io::ValidationReport report =
      tagnav::io::validate_dataset(scratch.directory(), &dataset);
  (void)report;
  scratch.restore();
  return 0;
}
