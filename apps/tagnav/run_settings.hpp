#pragma once
/// \file
/// How the multi-run commands (reproduce, benchmark, plan) turn their --seeds / -n and -j
/// options into the library's settings, written once for all of them.

#include <algorithm>
#include <cstdint>
#include <thread>
#include <vector>

namespace tagnav::cli {

/// --seeds when given, else seeds 1 .. seed_count (-n).
[[nodiscard]] inline std::vector<std::uint64_t> seeds_to_run(
    const std::vector<std::uint64_t>& seeds, unsigned seed_count) {
  if (!seeds.empty()) return seeds;
  std::vector<std::uint64_t> first;
  for (unsigned i = 1; i <= seed_count; ++i) first.push_back(i);
  return first;
}

/// -j when non-zero, else every core (at least one).
[[nodiscard]] inline unsigned threads_to_use(unsigned threads) {
  return threads != 0 ? threads : std::max(1U, std::thread::hardware_concurrency());
}

}  // namespace tagnav::cli
