#pragma once
// Private: the RMS summary of a bound over a time window.

#include <vector>

#include "tagnav/bound/pcrb.hpp"

namespace tagnav::bound::detail {

/// compute_bound with optional weights per rfid.csv row (expected readings, see
/// compute_expected_bound); null = every reading counts once.
[[nodiscard]] BoundResult compute_weighted_bound(const io::Dataset& dataset,
                                                 const std::vector<double>* reading_weights,
                                                 const ChannelInformation& information,
                                                 const BoundOptions& options,
                                                 const ProgressCallback& progress);

/// Fills the rms_* fields of `result` over the epochs in [start_s, end_s] (end < start = all).
void summarise(BoundResult& result, double start_s, double end_s);

}  // namespace tagnav::bound::detail
