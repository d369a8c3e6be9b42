// libFuzzer target: every method on a live stream (`tagnav locate DIR -m M --follow`): byte 0
// picks the method (mod the number of methods), the rest is the stream, read line by line as
// run_follow reads stdin (io::read_event_line, io::EventLineParser about valid_small's origin,
// io::StreamGuard with its default limits) into an estimator made on valid_small's site (its
// dataset.yaml and tags.csv, default options but tight's search capped — harness_config.hpp —,
// no ranging model).
// Invariants: no line ends the stream — a refused line is skipped, and `process` never throws
// for an event the guard admitted (a tagnav::Error there would end a live session); every
// estimate is finite, with a sound covariance and within 10 km of the map
// (estimate_invariants.hpp).
//
// Not fuzzed here, by design: a stream beyond kMaxSpanS after its first event is not fed
// further (each admitted jump may be up to the guard's limit; a method's work is the span at
// its output rate — the stream's length, not a fault — and would only time out).
#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "estimate_invariants.hpp"
#include "harness_config.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/estimators/registry.hpp"
#include "tagnav/estimators/run.hpp"
#include "tagnav/io/dataset_io.hpp"
#include "tagnav/io/event_line.hpp"
#include "tagnav/io/plausibility.hpp"

namespace {

constexpr double kMaxSpanS = 600.0;  // see the header

struct Site {
  tagnav::io::Dataset dataset =
      tagnav::io::read_dataset_site(std::string(TAGNAV_SOURCE_DIR) + "/tests/data/valid_small");
  tagnav::estimators::DatasetContext context{dataset, nullptr};
  tagnav::io::EventLineParser parser{&dataset.meta};
  std::vector<std::string> methods = tagnav::estimators::method_names();
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tagnav;
  static const Site site;
  if (size == 0) return 0;
  const std::string& method = site.methods[data[0] % site.methods.size()];
  std::unique_ptr<estimators::Estimator> estimator;
  try {
    estimator =
        estimators::make_estimator(method, site.context.context(), fuzz::harness_config(method));
  } catch (const Error&) {
    return 0;  // the method cannot run on this site at all (locate refuses before reading)
  }
  std::istringstream in(std::string(reinterpret_cast<const char*>(data) + 1, size - 1));
  io::StreamGuard guard({&site.dataset.meta, &site.dataset.tags});
  std::vector<estimators::Estimate> fresh;
  std::string line;
  std::size_t skipped = 0;
  bool started = false;
  double first_t = 0.0;
  while (true) {
    const io::LineStatus status = io::read_event_line(in, line, skipped);
    if (status == io::LineStatus::kEnd) break;
    if (status != io::LineStatus::kLine) continue;  // too long or cut: refused by run_follow
    const auto parsed = site.parser.parse(line);
    if (!parsed.event || !parsed.error.empty()) continue;
    if (guard.admit(*parsed.event)) continue;  // refused with its reason
    const double t = io::event_time(*parsed.event);
    if (!started) {
      started = true;
      first_t = t;
    }
    if (t - first_t > kMaxSpanS) break;
    estimator->process(*parsed.event, fresh);  // a throw here escapes: a finding
    fuzz::check_estimates(method, site.dataset.tags, site.context, fresh);
    fresh.clear();
  }
  estimator->finish(fresh);
  fuzz::check_estimates(method, site.dataset.tags, site.context, fresh);
  return 0;
}
