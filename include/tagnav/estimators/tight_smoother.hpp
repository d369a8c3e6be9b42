#pragma once
/// \file
/// Rauch–Tung–Striebel backward pass over the epoch records of TightFilter
/// ([Rauch65]; docs/methods/tight.md "Smoother"). The filter carries the joint Gaussian of
/// consecutive epochs (x_k−1, x_k | Z_1:k) through the readings between them, so with
/// J_k = C_k^T P_k|k^−1:
///   x^s_k−1 = x_k−1|k + J_k (x^s_k − x_k|k),
///   P^s_k−1 = P_k−1|k + J_k (P^s_k − P_k|k) J_k^T,
/// which is exact for the linearised model even with many readings inside an interval (the
/// classic RTS is the special case of no readings in between, x_k−1|k = x_k−1|k−1).

#include <cstddef>
#include <vector>

#include "tagnav/estimators/tight_filter.hpp"

namespace tagnav::estimators::tight {

/// A smoothed epoch.
struct SmoothedEpoch {
  double t = 0.0;
  State x = State::Zero();
  StateMatrix P = StateMatrix::Zero();
};

/// Smooths records[first, records.size()) backwards from the last one (which keeps its
/// filtered value). records[first] may have no previous epoch. Returns one SmoothedEpoch
/// per record, in time order.
[[nodiscard]] std::vector<SmoothedEpoch> smooth(const std::vector<EpochRecord>& records,
                                                std::size_t first = 0);

}  // namespace tagnav::estimators::tight
