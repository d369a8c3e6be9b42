// ReproOptions checks.
#include "tagnav/core/error.hpp"
#include "tagnav/repro/experiment.hpp"

namespace tagnav::repro {

void ReproOptions::validate() const {
  if (seeds.empty()) throw Error("", 0, "seeds", "at least one seed is needed");
  if (threads == 0) throw Error("", 0, "threads", "must be >= 1");
}

}  // namespace tagnav::repro
