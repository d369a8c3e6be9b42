// core::advise_huge_pages is advice only: whatever the kernel does with it, the buffer's
// contents and its owner are unchanged, and degenerate ranges are ignored.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <vector>

#include "tagnav/core/huge_pages.hpp"

namespace tagnav::core {
namespace {

TEST(HugePages, AdviceLeavesAReservedVectorsContentsAndStorageAlone) {
  std::vector<std::uint64_t> values;
  values.reserve((std::size_t{9} << 20) /
                 sizeof(std::uint64_t));  // 9 MB: aligned 2 MB pages inside
  const std::uint64_t* storage = values.data();
  advise_huge_pages(values);  // before the first touch, as the readers call it
  for (std::uint64_t i = 0; i < values.capacity(); ++i) values.push_back(i * 2654435761U);
  EXPECT_EQ(values.data(), storage);
  advise_huge_pages(values);  // again, on touched memory
  std::uint64_t expected = 0, sum = 0;
  for (std::uint64_t i = 0; i < values.size(); ++i) expected += i * 2654435761U;
  sum = std::accumulate(values.begin(), values.end(), std::uint64_t{0});
  EXPECT_EQ(sum, expected);
}

TEST(HugePages, DegenerateRangesAreIgnored) {
  advise_huge_pages(nullptr, std::size_t{64} << 20);
  std::vector<char> small(1000, 'x');
  advise_huge_pages(small);  // below kHugePageAdviceMinBytes
  EXPECT_EQ(std::count(small.begin(), small.end(), 'x'), 1000);
  const std::vector<int> empty;
  advise_huge_pages(empty);
  EXPECT_TRUE(empty.empty());
}

}  // namespace
}  // namespace tagnav::core
