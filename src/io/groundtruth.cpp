// Yaw and speed of a position-only ground truth (groundtruth.hpp).

#include "tagnav/io/groundtruth.hpp"

#include <cmath>
#include <cstddef>
#include <string>

#include "tagnav/core/error.hpp"
#include "text_format.hpp"

namespace tagnav::io {

void GroundTruthDerivation::validate() const {
  if (!(max_step_s > 0.0) || !std::isfinite(max_step_s)) {
    throw Error("", 0, "max_step_s",
                "must be a finite number > 0 s, found " + detail::format_double(max_step_s));
  }
  if (!(min_course_speed_mps >= 0.0) || !std::isfinite(min_course_speed_mps)) {
    throw Error(
        "", 0, "min_course_speed_mps",
        "must be a finite number >= 0 m/s, found " + detail::format_double(min_course_speed_mps));
  }
}

namespace {

// Velocity at row i from its neighbours (docs/dataset-format.md "Position only").
Eigen::Vector3d velocity_at(const std::vector<GroundTruthRecord>& r, std::size_t i,
                            double max_step_s) {
  const std::size_t n = r.size();
  const bool has_prev = i > 0;
  const bool has_next = i + 1 < n;
  const bool prev_near = has_prev && r[i].t - r[i - 1].t <= max_step_s;
  const bool next_near = has_next && r[i + 1].t - r[i].t <= max_step_s;
  auto difference = [&](std::size_t a, std::size_t b) -> Eigen::Vector3d {
    return (r[b].position - r[a].position) / (r[b].t - r[a].t);
  };
  if (prev_near && next_near) return difference(i - 1, i + 1);  // central
  if (prev_near) return difference(i - 1, i);
  if (next_near) return difference(i, i + 1);
  // An isolated row (or an end row next to a gap): the nearer neighbour all the same.
  if (has_prev && has_next) {
    return r[i].t - r[i - 1].t <= r[i + 1].t - r[i].t ? difference(i - 1, i) : difference(i, i + 1);
  }
  if (has_prev) return difference(i - 1, i);
  if (has_next) return difference(i, i + 1);
  return Eigen::Vector3d::Zero();  // a single row: no motion can be derived
}

}  // namespace

void derive_groundtruth_motion(std::vector<GroundTruthRecord>& records, bool derive_yaw,
                               bool derive_speed, const GroundTruthDerivation& options) {
  options.validate();
  if (!derive_yaw && !derive_speed) return;
  const std::size_t n = records.size();
  for (std::size_t i = 1; i < n; ++i) {
    TAGNAV_CHECK(records[i].t > records[i - 1].t,
                 "derive_groundtruth_motion needs strictly increasing times");
  }
  // First pass: velocities (from the unchanged positions), speeds and the moving rows' yaw.
  std::vector<double> yaw(n, 0.0);
  std::vector<bool> moving(n, false);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d v = velocity_at(records, i, options.max_step_s);
    if (derive_speed) records[i].speed = v.norm();
    const double horizontal = std::hypot(v.x(), v.y());
    if (horizontal >= options.min_course_speed_mps && horizontal > 0.0) {
      moving[i] = true;
      yaw[i] = std::atan2(v.y(), v.x());  // tagnav yaw: from east, counter-clockwise
    }
  }
  if (!derive_yaw) return;
  // Second pass: hold the last moving yaw through standstills; before the first moving row
  // use its yaw; a track that never moves keeps 0.
  std::size_t first_moving = n;
  for (std::size_t i = 0; i < n && first_moving == n; ++i) {
    if (moving[i]) first_moving = i;
  }
  double held = first_moving < n ? yaw[first_moving] : 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (moving[i]) held = yaw[i];
    records[i].yaw = held;
  }
}

}  // namespace tagnav::io
