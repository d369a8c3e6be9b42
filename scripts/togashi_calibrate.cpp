// Built by hand against a release tree (not part of the CMake build; docs/reproduction/togashi.md):
//   B=build/h-togrepro-rel/src; R=$B/CMakeFiles/tagnav_repro.dir
//   g++ -std=c++20 -O2 -DNDEBUG -Iinclude -isystem /usr/include/eigen3
//   scripts/togashi_calibrate.cpp \
//     $R/repro/togashi_runs.cpp.o $R/repro/togashi_experiments.cpp.o $R/repro/options.cpp.o \
//     $R/repro/presets.cpp.o $R/__/generated/embedded_presets.cpp.o \
//     $B/libtagnav_{report,eval,estimators,filter,sim,ranging,io,site,geo,math,core}.a \
//     -lyaml-cpp -lGeographicLib -lpthread -o /tmp/togashi_calibrate
// Calibration sweeps: overrides togashi profile values in code (key=value arguments) and prints
// T Fig. 6 / 8 / 9 numbers per course and spacing (mean over seeds 1..N).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>
#include "tagnav/repro/parallel.hpp"
#include "tagnav/repro/togashi_runs.hpp"
using namespace tagnav;
using namespace tagnav::repro::togashi;
int main(int argc, char** argv) {
  std::map<std::string, double> kv;
  std::string courses = "back,main";
  std::vector<double> spacings{0.25, 0.5, 1, 2, 5, 10, 20};
  int seeds = 3;
  bool four = false;
  double cutoff = 0;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto eq = a.find('=');
    std::string k = a.substr(0, eq), v = a.substr(eq + 1);
    if (k == "courses")
      courses = v;
    else if (k == "spacings") {
      spacings.clear();
      size_t p = 0;
      while (p < v.size()) {
        size_t q = v.find(',', p);
        if (q == std::string::npos) q = v.size();
        spacings.push_back(std::stod(v.substr(p, q - p)));
        p = q + 1;
      }
    } else if (k == "seeds")
      seeds = std::stoi(v);
    else if (k == "four")
      four = v == "1";
    else if (k == "cutoff")
      cutoff = std::stod(v);
    else
      kv[k] = std::stod(v);
  }
  std::vector<Drive> drives;
  for (double s : spacings) {
    if (courses.find("back") != std::string::npos) drives.push_back({Course::kBack, s});
    if (courses.find("main") != std::string::npos) drives.push_back({Course::kMain, s});
  }
  std::vector<RunConfig> configs{{8, cutoff}};
  if (four) configs.push_back({4, cutoff});
  std::vector<DriveResult> res(drives.size() * seeds);
  repro::parallel_for(res.size(), 2, [&](std::size_t j) {
    sim::Scenario sc = drive_scenario(drives[j / seeds]);
    auto& c = sc.channel;
    auto& imu = sc.sensors.imu;
    for (auto& [k, v] : kv) {
      if (k == "sigma")
        c.shadowing_sigma_db = v;
      else if (k == "dc")
        c.shadowing_decorrelation_m = v;
      else if (k == "k") {
        c.rician_k_db = v;
      } else if (k == "rayleigh") {
        if (v > 0) c.fading = sim::FadingModel::kRayleigh;
      } else if (k == "nofade") {
        if (v > 0) c.fading = sim::FadingModel::kNone;
      } else if (k == "air")
        c.air_time_s = v;
      else if (k == "capture")
        c.capture_threshold_db = v;
      else if (k == "spread")
        c.r1_spread_db = v;
      else if (k == "jitter")
        c.tx_jitter_s = v;
      else if (k == "quant")
        c.quantisation_step = v;
      else if (k == "accel")
        imu.accel_noise_mps2 = v;
      else if (k == "gyro")
        imu.gyro_noise_radps = v * M_PI / 180;
      else if (k == "abias")
        imu.accel_bias_mps2 = v;
      else if (k == "gbias")
        imu.gyro_bias_radps = v * M_PI / 180;
      else {
        std::fprintf(stderr, "bad key %s\n", k.c_str());
        std::exit(2);
      }
    }
    res[j] = run_scenario(sc, j % seeds + 1, configs);
  });
  double sim_s = 0, est_s = 0;
  for (auto& r : res) {
    sim_s += r.simulate_s;
    est_s += r.estimate_s;
  }
  std::printf(
      "course spacing | err8 mean [min..max] fix8%% lane8 | err4 mean fix4%% | pk max q3 med q1 "
      "mean\n");
  for (size_t d = 0; d < drives.size(); ++d) {
    for (size_t ci = 0; ci < configs.size(); ++ci) {
    }
    auto stat = [&](size_t ci, double& mean, double& lo, double& hi, double& fix, double& lane) {
      mean = 0;
      lo = 1e9;
      hi = -1;
      fix = 0;
      lane = 0;
      int n = 0;
      for (int s = 0; s < seeds; ++s) {
        const RunResult& r = res[d * seeds + s].runs[ci];
        fix += r.epochs ? 100.0 * r.fixes / r.epochs : 0;
        if (r.scored == 0) continue;
        mean += r.mean_error_m;
        lane += r.lane_rate;
        lo = std::min(lo, r.mean_error_m);
        hi = std::max(hi, r.mean_error_m);
        ++n;
      }
      fix /= seeds;
      if (n) {
        mean /= n;
        lane /= n;
      } else {
        mean = NAN;
        lo = hi = NAN;
      }
    };
    double m, lo, hi, fx, ln;
    stat(0, m, lo, hi, fx, ln);
    std::printf("%s %5g | %5.2f [%5.2f..%5.2f] %5.1f %4.2f", course_name(drives[d].course).c_str(),
                drives[d].spacing_m, m, lo, hi, fx, ln);
    if (four) {
      stat(1, m, lo, hi, fx, ln);
      std::printf(" | %5.2f %5.1f", m, fx);
    }
    std::vector<double> pk;
    for (int s = 0; s < seeds; ++s)
      for (int p : res[d * seeds + s].packets_per_s) pk.push_back(p);
    std::sort(pk.begin(), pk.end());
    auto q = [&](double f) {
      return pk.empty() ? NAN : pk[(size_t)std::lround(f * (pk.size() - 1))];
    };
    double mean_pk = 0;
    for (double p : pk) mean_pk += p;
    mean_pk /= std::max<size_t>(1, pk.size());
    std::printf(" | %3.0f %3.0f %3.0f %3.0f %5.1f\n", q(1), q(0.75), q(0.5), q(0.25), mean_pk);
  }
  if (getenv("TL"))
    for (size_t d = 0; d < drives.size(); ++d) {
      std::printf("%s %g:", course_name(drives[d].course).c_str(), drives[d].spacing_m);
      for (auto& e : res[d * seeds].runs[0].timeline)
        std::printf(" %.0f:%s%.2f%s", e.t, e.fix ? "" : "-", e.fix ? e.error_m : 0.0,
                    e.end ? "e" : "");
      std::printf("  lat %.2f along %.2f\n", res[d * seeds].runs[0].lateral_abs_m,
                  res[d * seeds].runs[0].along_bias_m);
    }
  std::printf("cpu: simulate %.1f s, estimate %.1f s\n", sim_s, est_s);
}
