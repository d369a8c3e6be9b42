// Built by hand against a release tree (not part of the CMake build; docs/reproduction/togashi.md):
//   B=build/h-togrepro-rel/src; R=$B/CMakeFiles/tagnav_repro.dir
//   g++ -std=c++20 -O2 -DNDEBUG -Iinclude -isystem /usr/include/eigen3
//   scripts/togashi_reproduce.cpp \
//     $R/repro/togashi_runs.cpp.o $R/repro/togashi_experiments.cpp.o $R/repro/options.cpp.o \
//     $R/repro/presets.cpp.o $R/__/generated/embedded_presets.cpp.o \
//     $B/libtagnav_{report,eval,estimators,filter,sim,ranging,io,site,geo,math,core}.a \
//     -lyaml-cpp -lGeographicLib -lpthread -o /tmp/togashi_reproduce
// The whole reproduction through the library call: togashi_reproduce [threads] [ids...].
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <variant>
#include "tagnav/repro/experiment.hpp"
using namespace tagnav;
int main(int argc, char** argv) {
  repro::ReproOptions o;
  o.threads = argc > 1 ? std::stoi(argv[1]) : 2;
  for (int i = 2; i < argc; ++i) o.only.push_back(argv[i]);
  auto t0 = std::chrono::steady_clock::now();
  auto r = repro::reproduce_togashi(o);
  double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%s\n\n", r.summary.c_str());
  for (auto& t : r.tables) {
    std::printf("### %s\n|", t.title.c_str());
    for (auto& c : t.columns) std::printf(" %s |", c.c_str());
    std::printf("\n|");
    for (size_t i = 0; i < t.columns.size(); ++i) std::printf(" --- |");
    std::printf("\n");
    for (auto& row : t.rows) {
      std::printf("|");
      for (auto& c : row) {
        if (auto* d = std::get_if<double>(&c)) {
          if (std::isnan(*d))
            std::printf(" – |");
          else
            std::printf(" %.*f |", t.precision, *d);
        } else
          std::printf(" %s |", std::get<std::string>(c).c_str());
      }
      std::printf("\n");
    }
    std::printf("\n");
  }
  for (auto& f : r.figures) {
    std::printf("figure %s: %zu series\n", f.id.c_str(), f.series.size());
  }
  for (auto& m : r.messages) std::printf("- %s\n", m.c_str());
  std::printf("wall %.2f s\n", wall);
}
