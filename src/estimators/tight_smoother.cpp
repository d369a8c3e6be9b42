#include "tagnav/estimators/tight_smoother.hpp"

#include <Eigen/Cholesky>

#include "tagnav/math/angles.hpp"

namespace tagnav::estimators::tight {

std::vector<SmoothedEpoch> smooth(const std::vector<EpochRecord>& records, std::size_t first) {
  std::vector<SmoothedEpoch> out;
  if (first >= records.size()) return out;
  out.resize(records.size() - first);
  std::size_t k = records.size() - 1;
  out.back() = {records[k].t, records[k].x, records[k].P};
  for (; k > first; --k) {
    const EpochRecord& current = records[k];
    SmoothedEpoch& later = out[k - first];
    SmoothedEpoch& earlier = out[k - 1 - first];
    earlier.t = records[k - 1].t;
    if (!current.has_previous) {  // a restart: nothing links the two epochs
      earlier.x = records[k - 1].x;
      earlier.P = records[k - 1].P;
      continue;
    }
    // J = C^T P^-1: solve P X = C, J = X^T (P symmetric).
    const Eigen::LDLT<StateMatrix> ldlt(current.P);
    const StateMatrix J = ldlt.solve(current.C).transpose();
    State difference = later.x - current.x;
    difference(kYaw) = math::wrap_angle(difference(kYaw));
    earlier.x = current.x_previous + J * difference;
    earlier.x(kYaw) = math::wrap_angle(earlier.x(kYaw));
    earlier.P = current.P_previous + J * (later.P - current.P) * J.transpose();
    earlier.P = 0.5 * (earlier.P + earlier.P.transpose()).eval();
  }
  return out;
}

}  // namespace tagnav::estimators::tight
