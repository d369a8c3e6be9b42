#pragma once
// Private: the RMS summary of a bound over a time window.

#include "tagnav/bound/pcrb.hpp"

namespace tagnav::bound::detail {

/// Fills the rms_* fields of `result` over the epochs in [start_s, end_s] (end < start = all).
void summarise(BoundResult& result, double start_s, double end_s);

}  // namespace tagnav::bound::detail
