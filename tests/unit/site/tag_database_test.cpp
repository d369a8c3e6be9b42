#include "tagnav/site/tag_database.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "tagnav/core/error.hpp"

namespace tagnav::site {
namespace {

using ::testing::HasSubstr;
using ::testing::UnorderedElementsAreArray;

std::vector<Tag> random_tags(std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> along(0.0, 500.0);
  std::uniform_real_distribution<double> across(-10.0, 10.0);
  std::uniform_real_distribution<double> up(0.0, 3.0);
  std::vector<Tag> tags(n);
  for (std::size_t i = 0; i < n; ++i) {
    tags[i].id = 1000 + 7 * i;  // sparse ids
    tags[i].position_enu = Eigen::Vector3d(along(rng), across(rng), up(rng));
  }
  return tags;
}

std::vector<std::size_t> brute_force(const std::vector<Tag>& tags, const Eigen::Vector3d& p,
                                     double r) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < tags.size(); ++i) {
    if ((tags[i].position_enu - p).norm() < r) out.push_back(i);
  }
  return out;
}

TEST(TagDatabase, EmptyDatabaseFindsNothing) {
  const TagDatabase db;
  EXPECT_TRUE(db.empty());
  EXPECT_EQ(db.find(1), nullptr);
  EXPECT_TRUE(db.within_radius(Eigen::Vector3d::Zero(), 100.0).empty());
}

TEST(TagDatabase, FindsEveryIdAndRejectsUnknownOnes) {
  const auto tags = random_tags(300, 1);
  const TagDatabase db(tags);
  ASSERT_EQ(db.size(), tags.size());
  for (const auto& tag : tags) {
    const Tag* found = db.find(tag.id);
    ASSERT_NE(found, nullptr) << tag.id;
    EXPECT_EQ(found->id, tag.id);
    EXPECT_EQ(found->position_enu, tag.position_enu);
  }
  EXPECT_EQ(db.find(1001), nullptr);  // between the sparse ids
  EXPECT_EQ(db.find(0), nullptr);
}

TEST(TagDatabase, RadiusQueryMatchesBruteForce) {
  const auto tags = random_tags(2000, 2);
  const TagDatabase db(tags);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> along(-20.0, 520.0);
  std::uniform_real_distribution<double> across(-15.0, 15.0);
  std::uniform_real_distribution<double> radius(0.0, 30.0);
  std::size_t total = 0;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p(along(rng), across(rng), 1.0);
    const double r = radius(rng);
    const auto expected = brute_force(tags, p, r);
    total += expected.size();
    EXPECT_THAT(db.within_radius(p, r), UnorderedElementsAreArray(expected)) << "query " << i;
  }
  EXPECT_GT(total, 1000u);  // the queries really returned tags
}

TEST(TagDatabase, DuplicateIdIsAnErrorNamingTheId) {
  auto tags = random_tags(10, 4);
  tags[7].id = tags[2].id;
  try {
    const TagDatabase db(tags);
    FAIL() << "duplicate accepted";
  } catch (const Error& error) {
    EXPECT_THAT(error.what(), HasSubstr(std::to_string(tags[2].id)));
    EXPECT_EQ(error.where().field, "tag_id");
  }
}

TEST(TagDatabase, NonFinitePositionIsAnError) {
  auto tags = random_tags(3, 5);
  tags[1].position_enu.y() = std::nan("");
  EXPECT_THROW(TagDatabase{tags}, Error);
}

TEST(TagDatabase, CopiesAndMovesKeepWorkingIndices) {
  const auto tags = random_tags(100, 6);
  const Eigen::Vector3d p(250.0, 0.0, 1.0);
  const auto expected = brute_force(tags, p, 40.0);
  TagDatabase original(tags);
  TagDatabase copy(original);
  TagDatabase assigned;
  assigned = copy;
  TagDatabase moved(std::move(original));
  TagDatabase move_assigned;
  move_assigned = std::move(copy);
  for (const TagDatabase* db : {&assigned, &moved, &move_assigned}) {
    EXPECT_THAT(db->within_radius(p, 40.0), UnorderedElementsAreArray(expected));
    ASSERT_NE(db->find(tags[5].id), nullptr);
    EXPECT_EQ(db->find(tags[5].id)->position_enu, tags[5].position_enu);
  }
}

}  // namespace
}  // namespace tagnav::site
