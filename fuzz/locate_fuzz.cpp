// libFuzzer target: every method on a dataset with one file replaced (`tagnav locate DIR -m M`),
// for issue 15's "no input makes any method output NaN, inf or a position more than 10 km from
// the road". Byte 0 picks the method (mod the number of methods); the rest replaces one file of
// tests/data/valid_small as in the dataset target ("<file name>\n" + content, else file number
// byte 1 mod 6 with the whole rest). Each method runs with its default options, tight's start
// search capped (harness_config.hpp). `read_dataset_inputs` refusing it (tagnav::Error) and the
// method refusing it (tagnav::Error: an input it cannot use, as `locate` reports) are answers.
// Invariant: every estimate the method gives has a finite position (and velocity, yaw,
// covariance where it reports them), a symmetric covariance with non-negative variances, and a
// horizontal position within 10 km of the map (the road's centreline and the tags).
//
// Not fuzzed here, by design: datasets spanning more than kMaxSpanS. A method's work grows with
// the span it must cover at its output rate (a file with rows at 0 s and 1e9 s asks for 1e10
// epochs); that is the file's length, not a parser or filter fault, and would only time out.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "estimate_invariants.hpp"
#include "harness_config.hpp"
#include "scratch_dataset.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/estimators/registry.hpp"
#include "tagnav/estimators/run.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/io/dataset_io.hpp"

namespace {

constexpr double kMaxSpanS = 600.0;  // see the header

template <typename Records>
void widen_span(const Records& records, double& first, double& last) {
  for (const auto& r : records) {
    first = std::min(first, r.t);
    last = std::max(last, r.t);
  }
}

double span_s(const tagnav::io::Dataset& d) {
  double first = std::numeric_limits<double>::infinity();
  double last = -first;
  widen_span(d.rfid, first, last);
  widen_span(d.imu, first, last);
  widen_span(d.wheel, first, last);
  widen_span(d.compass, first, last);
  widen_span(d.ranges, first, last);
  widen_span(d.gnss, first, last);
  widen_span(d.odometry, first, last);
  return last >= first ? last - first : 0.0;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static tagnav::fuzz::ScratchDataset scratch(
      "locate", {"dataset.yaml", "tags.csv", "rfid.csv", "imu.csv", "wheel.csv", "compass.csv"});
  static const std::vector<std::string> methods = tagnav::estimators::method_names();
  if (size < 2) return 0;
  const std::string& method = methods[data[0] % methods.size()];
  scratch.replace(std::string_view(reinterpret_cast<const char*>(data) + 1, size - 1), data[1]);
  try {
    const tagnav::io::Dataset dataset = tagnav::io::read_dataset_inputs(scratch.directory());
    if (span_s(dataset) <= kMaxSpanS) {
      const tagnav::estimators::DatasetContext context(dataset, nullptr);
      const auto run = tagnav::estimators::run_method(method, tagnav::fuzz::harness_config(method),
                                                      dataset, context);
      tagnav::fuzz::check_estimates(method, dataset.tags, context, run.estimates);
    }
  } catch (const tagnav::Error&) {
  }
  scratch.restore();
  return 0;
}
