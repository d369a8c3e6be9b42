// reproduce_song: the experiment list and option errors (fast). The runs themselves, with
// the papers' qualitative results on fixed seeds, are in song_repro_slow_test.cpp.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "tagnav/core/error.hpp"
#include "tagnav/repro/experiment.hpp"

namespace tagnav::repro {
namespace {

TEST(SongRepro, ListsThePapersExperiments) {
  std::set<std::string> ids;
  for (const auto& info : song_experiments()) {
    ids.insert(info.id);
    EXPECT_FALSE(info.description.empty()) << info.id;
  }
  EXPECT_EQ(ids, (std::set<std::string>{"table1", "table2", "table3", "table4", "fig16",
                                        "nonholonomic"}));
}

TEST(SongRepro, RejectsUnknownExperimentAndBadOptions) {
  ReproOptions options;
  options.only = {"table9"};
  EXPECT_THROW((void)reproduce_song(options), Error);
  options.only = {"table1"};
  options.seeds.clear();
  EXPECT_THROW((void)reproduce_song(options), Error);
}

}  // namespace
}  // namespace tagnav::repro
