#pragma once
// Shared helpers of the ranging tests: synthetic calibration data (a log-distance channel
// with optional Gaussian shadowing, drawn from a fixed seed) and the first error of a
// calibration sample file.

#include <cmath>
#include <cstdint>
#include <random>
#include <sstream>
#include <string>

#include "tagnav/core/error.hpp"
#include "tagnav/ranging/calibration.hpp"

namespace tagnav::ranging::testing {

/// Song's collection grid (S §6.1): 0.1–1.5 m every 0.1 m, then to 9 m every 0.25 m.
inline std::vector<double> song_distances() {
  std::vector<double> d;
  for (int i = 1; i <= 15; ++i) d.push_back(0.1 * i);
  for (int i = 1; i <= 30; ++i) d.push_back(1.5 + 0.25 * i);
  return d;
}

/// `repeats` samples per distance of r = r1 − 10 n log10 d + N(0, sigma²).
inline SampleSet log_distance_samples(const std::vector<double>& distances, double r1, double n,
                                      double sigma, int repeats, std::uint64_t seed) {
  SampleSet set;
  set.source = "synthetic";
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::size_t line = 2;
  for (int k = 0; k < repeats; ++k) {
    for (const double d : distances) {
      Sample s;
      s.distance = d;
      s.rssi = r1 - 10.0 * n * std::log10(d) + (sigma > 0.0 ? sigma * noise(rng) : 0.0);
      s.line = line++;
      set.samples.push_back(s);
    }
  }
  return set;
}

/// LS-SVM options sized for Debug/ASan test runs: the (γ, σ) search costs O(n³) per candidate
/// and unoptimised Eigen is ~30× slower, so it runs on ≤ 60 stratified samples and a 6×6 grid.
inline CalibrationOptions fast_options() {
  CalibrationOptions o;
  o.lssvm.max_search_samples = 60;
  o.lssvm.search.gamma_points = 6;
  o.lssvm.search.sigma_points = 6;
  o.lssvm.search.max_local_evaluations = 20;
  o.fixed_size.lssvm = o.lssvm;
  return o;
}

/// The first issue ("s.csv:LINE: field: message") of reading `text` as a calibration sample
/// file named s.csv, or "no error" when it reads.
inline std::string first_samples_error(const std::string& text) {
  std::istringstream in(text);
  try {
    (void)read_samples_csv(in, "s.csv");
  } catch (const Error& e) {
    return e.issues().front().to_string();
  }
  return "no error";
}

}  // namespace tagnav::ranging::testing
