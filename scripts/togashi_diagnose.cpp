// Built by hand against a release tree (not part of the CMake build; docs/reproduction/togashi.md):
//   B=build/h-togrepro-rel/src; R=$B/CMakeFiles/tagnav_repro.dir
//   g++ -std=c++20 -O2 -DNDEBUG -Iinclude -isystem /usr/include/eigen3 scripts/togashi_diagnose.cpp
//   \
//     $R/repro/togashi_runs.cpp.o $R/repro/togashi_experiments.cpp.o $R/repro/options.cpp.o \
//     $R/repro/presets.cpp.o $R/__/generated/embedded_presets.cpp.o \
//     $B/libtagnav_{report,eval,estimators,filter,sim,ranging,io,site,geo,math,core}.a \
//     -lyaml-cpp -lGeographicLib -lpthread -o /tmp/togashi_diagnose
// Diagnostics: one drive (course spacing noise_free [yaml-options] [seeds]); env V=1 prints
// epochs, CONST=1 drops the speed phases, AIR=x sets the air time, H=x the antenna height,
// SLOPE=g a constant road gradient.
#include <yaml-cpp/yaml.h>
#include <cmath>
#include <cstdio>
#include <string>
#include "tagnav/estimators/run.hpp"
#include "tagnav/estimators/togashi.hpp"
#include "tagnav/eval/metrics.hpp"
#include "tagnav/repro/togashi_runs.hpp"
#include "tagnav/sim/simulate.hpp"
using namespace tagnav;
using namespace tagnav::repro::togashi;
int main(int argc, char** argv) {
  Course course = std::string(argv[1]) == "main" ? Course::kMain : Course::kBack;
  double spacing = std::stod(argv[2]);
  bool noisefree = std::string(argv[3]) == "1";
  std::string yaml = argc > 4 ? argv[4] : "{}";
  int seeds = argc > 5 ? std::stoi(argv[5]) : 1;
  bool verbose = getenv("V") != nullptr;
  double tot = 0, lat = 0;
  for (int seed = 1; seed <= seeds; ++seed) {
    sim::Scenario sc = drive_scenario({course, spacing});
    if (getenv("H")) {
      for (auto& a : sc.vehicle.antennas) a.z() = std::stod(getenv("H"));
    }
    if (noisefree) {
      auto& c = sc.channel;
      c.r1_spread_db = 0;
      c.shadowing_sigma_db = 0;
      c.fading = sim::FadingModel::kNone;
      c.quantisation_step = 0;
      auto& imu = sc.sensors.imu;
      imu.accel_noise_mps2 = 0;
      imu.gyro_noise_radps = 0;
      imu.accel_bias_mps2 = 0;
      imu.accel_bias_walk_mps2_per_sqrt_s = 0;
      imu.gyro_bias_radps = 0;
      imu.gyro_bias_walk_radps_per_sqrt_s = 0;
    }
    if (getenv("CONST")) sc.motion.phases.clear();
    // SLOPE=g: a constant road gradient (rise over run) from the start, to test the level
    // frame on a non-flat road.
    if (getenv("SLOPE")) sc.road.centreline.gradient = {{0.0, std::stod(getenv("SLOPE"))}};
    if (getenv("AIR")) sc.channel.air_time_s = std::stod(getenv("AIR"));
    io::Dataset ds = sim::simulate(sc, seed);
    estimators::DatasetContext ctx(ds, nullptr);
    estimators::TogashiEstimator est(ctx.context(),
                                     estimators::TogashiOptions::from_yaml(YAML::Load(yaml)));
    auto run = estimators::run_estimator(est, ds, ctx.road());
    eval::MetricsOptions mo;
    mo.exclude_ends = true;
    auto m = eval::evaluate(run.estimates, ds.groundtruth, ctx.road(), mo);
    tot += m.horizontal.mean;
    lat += m.lateral_abs.mean;
    if (verbose) {
      for (auto& x : run.estimates) {
        const auto& gt = ds.groundtruth;
        size_t k = 0;
        while (k + 1 < gt.size() && gt[k].t < x.t) ++k;
        std::printf("vel t %.0f est (%.2f %.2f) heading %.1f truth speed %.2f yaw %.1f\n", x.t,
                    x.velocity.x(), x.velocity.y(),
                    std::atan2(x.velocity.y(), x.velocity.x()) * 57.3, gt[k].speed,
                    gt[k].yaw * 57.3);
      }
      for (auto& e : m.per_epoch)
        std::printf("t %.0f err %.2f lat %+.2f along %+.2f yawerr %.1f deg sig %d\n", e.t,
                    e.horizontal_m, e.lateral_m, e.along_m, e.yaw_error_rad * 57.3, e.signals_used);
      for (auto& ep : est.epochs()) {
        std::printf("epoch %.0f fix %d boot %d m %d recomp %d (%.3f m):", ep.t, ep.fix,
                    ep.bootstrap, ep.max_exponent_reached, ep.recompensation_iterations,
                    ep.recompensation_change_m);
        for (size_t a = 0; a < ep.antenna_enu.size(); ++a) {
          // truth antenna position
          const auto& gt = ds.groundtruth;
          size_t k = 0;
          while (k + 1 < gt.size() && gt[k].t < ep.t) ++k;
          Eigen::Vector3d arm = ds.meta.antennas[a];
          double c = std::cos(gt[k].yaw), s = std::sin(gt[k].yaw);
          Eigen::Vector3d truth =
              gt[k].position +
              Eigen::Vector3d(c * arm.x() - s * arm.y(), s * arm.x() + c * arm.y(), arm.z());
          std::printf(" %.1f", (ep.antenna_enu[a] - truth).head<2>().norm());
        }
        std::printf("\n");
      }
    }
    std::printf("seed %d mean %.2f lat %.2f along %.2f yaw %.1f deg fixes %zu\n", seed,
                m.horizontal.mean, m.lateral_abs.mean, m.along_bias_m, m.yaw_abs.mean * 57.3,
                run.estimates.size());
  }
  std::printf("avg mean %.2f lat %.2f\n", tot / seeds, lat / seeds);
}
