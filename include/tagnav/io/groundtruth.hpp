#pragma once
/// \file
/// Yaw and speed of a position-only ground truth (groundtruth.csv without `yaw` / `speed`
/// columns, dataset format version 2), derived from the positions by finite differences.
/// docs/dataset-format.md, "groundtruth.csv", states the rule and its accuracy.

#include <vector>

#include "tagnav/io/records.hpp"

namespace tagnav::io {

/// Options of the derivation; the defaults are the documented rule of the dataset format.
struct GroundTruthDerivation {
  /// A neighbour row further than this from row i [s] is not used for its velocity (a gap in
  /// the track); > 0. 1 s: the default largest truth gap `evaluate` interpolates across.
  double max_step_s = 1.0;
  /// Horizontal speed [m/s] below which the direction of a position difference is noise and
  /// the yaw of the last moving row is held instead; >= 0.
  double min_course_speed_mps = 0.1;
  void validate() const;  ///< throws tagnav::Error naming the broken field
};

/// Overwrites `yaw` (when `derive_yaw`) and `speed` (when `derive_speed`) of every record from
/// the positions: velocity by central differences over the neighbours within max_step_s
/// (one-sided where only one is, the nearer one where none is); speed = |v| (3-D); yaw =
/// atan2(v_north, v_east) where the horizontal speed reaches min_course_speed_mps, else held
/// from the last moving row (the first moving row's yaw before it; 0 if none moves).
/// `records` must be sorted by strictly increasing time (read_dataset guarantees it). Rows
/// are left unchanged when neither flag is set; a single row gets speed 0 and yaw 0.
void derive_groundtruth_motion(std::vector<GroundTruthRecord>& records, bool derive_yaw,
                               bool derive_speed, const GroundTruthDerivation& options = {});

}  // namespace tagnav::io
