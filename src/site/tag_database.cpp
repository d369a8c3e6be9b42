#include "tagnav/site/tag_database.hpp"

#include <algorithm>
#include <cmath>
#include <nanoflann.hpp>
#include <string>
#include <unordered_map>
#include <utility>

#include "tagnav/core/error.hpp"

namespace tagnav::site {
namespace {

// nanoflann dataset adaptor over the tag vector (positions are read in place, never copied).
struct TagCloud {
  const std::vector<Tag>* tags = nullptr;
  [[nodiscard]] std::size_t kdtree_get_point_count() const { return tags->size(); }
  [[nodiscard]] double kdtree_get_pt(std::size_t i, std::size_t dim) const {
    return (*tags)[i].position_enu[static_cast<Eigen::Index>(dim)];
  }
  template <class BoundingBox>
  bool kdtree_get_bbox(BoundingBox& /*bb*/) const {
    return false;  // let nanoflann compute it
  }
};

using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, TagCloud>,
                                                   TagCloud, 3, std::size_t>;

// Leaf size 10: nanoflann's default; a radius query touches few leaves for road layouts.
constexpr std::size_t kLeafSize = 10;

}  // namespace

struct TagDatabase::Index {
  TagCloud cloud;
  std::unordered_map<TagId, std::size_t> by_id;
  std::unique_ptr<KdTree> tree;

  explicit Index(const std::vector<Tag>& tags) {
    cloud.tags = &tags;
    by_id.reserve(tags.size());
    for (std::size_t i = 0; i < tags.size(); ++i) {
      if (!tags[i].position_enu.allFinite()) {
        throw Error("", 0, "tags[" + std::to_string(i) + "].position",
                    "tag " + std::to_string(tags[i].id) + " has a non-finite position");
      }
      const auto [it, inserted] = by_id.emplace(tags[i].id, i);
      if (!inserted) {
        throw Error("", 0, "tag_id",
                    "duplicate tag id " + std::to_string(tags[i].id) + " (entries " +
                        std::to_string(it->second) + " and " + std::to_string(i) + ")");
      }
    }
    if (!tags.empty()) {
      tree =
          std::make_unique<KdTree>(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(kLeafSize));
      tree->buildIndex();
    }
  }
};

TagDatabase::TagDatabase() : index_(std::make_unique<Index>(tags_)) {}
TagDatabase::~TagDatabase() = default;

TagDatabase::TagDatabase(std::vector<Tag> tags)
    : tags_(std::move(tags)), index_(std::make_unique<Index>(tags_)) {}

// The index points into tags_, so copies rebuild it over their own vector.
TagDatabase::TagDatabase(const TagDatabase& other)
    : tags_(other.tags_), index_(std::make_unique<Index>(tags_)) {}

TagDatabase& TagDatabase::operator=(const TagDatabase& other) {
  if (this != &other) {
    tags_ = other.tags_;
    index_ = std::make_unique<Index>(tags_);
  }
  return *this;
}

// A moved std::vector keeps its buffer, but the cloud holds a pointer to the vector object
// itself, so re-point it at the new owner.
TagDatabase::TagDatabase(TagDatabase&& other) noexcept
    : tags_(std::move(other.tags_)), index_(std::move(other.index_)) {
  if (index_) index_->cloud.tags = &tags_;
}

TagDatabase& TagDatabase::operator=(TagDatabase&& other) noexcept {
  if (this != &other) {
    tags_ = std::move(other.tags_);
    index_ = std::move(other.index_);
    if (index_) index_->cloud.tags = &tags_;
  }
  return *this;
}

const Tag* TagDatabase::find(TagId id) const {
  if (!index_) return nullptr;
  const auto it = index_->by_id.find(id);
  return it == index_->by_id.end() ? nullptr : &tags_[it->second];
}

std::vector<std::size_t> TagDatabase::within_radius(const Eigen::Vector3d& p_enu,
                                                    double radius_m) const {
  std::vector<std::size_t> result;
  if (!index_ || !index_->tree || !(radius_m >= 0.0) || !p_enu.allFinite()) return result;
  std::vector<std::pair<std::size_t, double>> matches;
  const double query[3] = {p_enu.x(), p_enu.y(), p_enu.z()};
  nanoflann::SearchParams params;
  params.sorted = false;
  // L2_Simple_Adaptor compares squared distances.
  index_->tree->radiusSearch(query, radius_m * radius_m, matches, params);
  result.reserve(matches.size());
  for (const auto& match : matches) result.push_back(match.first);
  return result;
}

}  // namespace tagnav::site
