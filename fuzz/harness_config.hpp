#pragma once
// The options the method-running fuzz targets (locate_fuzz.cpp, follow_fuzz.cpp) give each
// method: the defaults, except tight's start search, which is capped at kSearchHypotheses
// hypotheses instead of start.max_hypotheses' 3,000.
//
// Why: tight's start search propagates every hypothesis with every IMU sample and scores it
// with every reading, so with the default cap one input of a few lines costs tight ~70 ms
// (up to 0.55 s) under ASan, against ~1 ms for every other method: 99 % of follow's time
// (session 18, 150 corpus inputs timed one by one), ~110 executions per second. The cap is
// the search's own option (a denser grid is widened to fit it, TightOptions::Start), so the
// same code runs — grid, scoring, pruning, commit, re-search — on fewer hypotheses; what the
// targets check (finite estimates, sound covariances, nothing 10 km from the map, no throw
// from an admitted event) does not depend on how many there are.
#include <yaml-cpp/yaml.h>

#include <string>

namespace tagnav::fuzz {

inline constexpr int kSearchHypotheses = 100;

inline YAML::Node harness_config(const std::string& method) {
  YAML::Node config(YAML::NodeType::Map);
  if (method == "tight") config["start"]["max_hypotheses"] = kSearchHypotheses;
  return config;
}

}  // namespace tagnav::fuzz
