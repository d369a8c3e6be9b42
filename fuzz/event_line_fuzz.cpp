// libFuzzer target: the live-input line parser and the stream gate (locate --follow).
// Invariants: never throws; a parsed event formats back to a line that parses to the same
// event (round trip); error messages stay short whatever the input (echoed tokens are cut).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>
#include <string_view>

#include "tagnav/io/event_line.hpp"
#include "tagnav/io/plausibility.hpp"

namespace {
const tagnav::io::DatasetMeta& meta() {
  static const tagnav::io::DatasetMeta m = [] {
    tagnav::io::DatasetMeta value;
    value.antennas = {Eigen::Vector3d(1.5, 0.8, 1.2), Eigen::Vector3d(-1.5, -0.8, 1.2)};
    return value;
  }();
  return m;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tagnav::io;
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::istringstream in(text);
  StreamGuard guard({&meta(), nullptr});
  std::string line;
  std::size_t skipped = 0;
  while (true) {
    const LineStatus status = read_event_line(in, line, skipped);
    if (status == LineStatus::kEnd) break;
    if (line.size() > kMaxEventLineBytes) std::abort();  // the reader's memory bound
    const EventLineResult parsed = parse_event_line(line);
    // Messages echo at most a few cut tokens: bounded whatever the line holds.
    if (parsed.error.size() > 400) std::abort();
    if (!parsed.event) continue;
    const std::string again = format_event_line(*parsed.event);
    const EventLineResult reparsed = parse_event_line(again);
    if (!reparsed.event || format_event_line(*reparsed.event) != again) std::abort();
    (void)guard.admit(*parsed.event);
  }
  return 0;
}
