#pragma once
/// \file
/// Tag database: id -> position (ENU) with optional per-tag calibration, and fast radius
/// queries for the estimators and the simulator.

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <vector>

#include "tagnav/site/tag_id.hpp"

namespace tagnav::site {

/// One fixed tag.
struct Tag {
  TagId id = 0;
  Eigen::Vector3d position_enu = Eigen::Vector3d::Zero();  ///< [m]
  std::optional<double> r1;  ///< RSSI at 1 m for this tag (dataset RSSI unit), if calibrated
  std::optional<double> tx_interval_s;  ///< transmit interval [s], if known
  int boundary = -1;                    ///< lane boundary / wall index it sits on, -1 = unknown
};

/// Immutable-after-build collection of tags with O(log n) id look-up and radius queries.
class TagDatabase {
 public:
  TagDatabase();
  ~TagDatabase();
  TagDatabase(const TagDatabase&);
  TagDatabase& operator=(const TagDatabase&);
  TagDatabase(TagDatabase&&) noexcept;
  TagDatabase& operator=(TagDatabase&&) noexcept;

  /// Builds the id map (hash, O(1) average) and a nanoflann k-d tree over the positions.
  /// Throws tagnav::Error (field "tag_id") on a duplicate id, naming the id and both entries,
  /// and on a non-finite position.
  explicit TagDatabase(std::vector<Tag> tags);

  [[nodiscard]] std::size_t size() const noexcept { return tags_.size(); }
  [[nodiscard]] bool empty() const noexcept { return tags_.empty(); }
  [[nodiscard]] const std::vector<Tag>& tags() const noexcept { return tags_; }
  /// Tag with this id, or nullptr when unknown.
  [[nodiscard]] const Tag* find(TagId id) const;
  /// Indices (into tags()) of all tags strictly closer than radius_m (3-D Euclidean) to p_enu,
  /// unordered. Empty for a negative / NaN radius or a non-finite point. O(log n + k).
  [[nodiscard]] std::vector<std::size_t> within_radius(const Eigen::Vector3d& p_enu,
                                                       double radius_m) const;

 private:
  std::vector<Tag> tags_;
  struct Index;  // id map + spatial index (implementation detail)
  std::unique_ptr<Index> index_;
};

}  // namespace tagnav::site
