// dataset.yaml's long centrelines are read without yaml-cpp building a node per number (the
// lift-out of src/io/dataset_yaml.cpp): the points, and every message about a broken file,
// must be exactly what the full yaml-cpp read gives. The full read is forced by a comment on
// the first point's line (a comment in the block disqualifies the lift-out and changes no
// line number), so each case compares the two reads of the same content.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "io_test_util.hpp"
#include "tagnav/io/dataset_io.hpp"

namespace tagnav::io {
namespace {

using test::example_dataset;
using test::read_text;
using test::replace_line;
using test::ScratchDir;
using test::write_text;

// More points than the lift-out's threshold (64), with coordinates that need 17 digits.
constexpr int kPoints = 300;

Dataset long_road_dataset() {
  Dataset d = example_dataset();
  geo::RoadSpec road = *d.meta.road;
  road.centreline.clear();
  for (int i = 0; i < kPoints; ++i) {
    // A gentle arc (turns far below the 90 degree limit), with negative and fractional values.
    const double s = 2.0 * i;
    road.centreline.emplace_back(s - 100.0 + 1.0 / 3.0, 1e-3 * s * s / 7.0 - 0.1,
                                 std::sin(0.01 * i) / 3.0);
  }
  d.meta.road = road;
  return d;
}

// 1-based line of `needle` in the text of `path` (first line that equals it), 0 if none.
std::size_t line_of(const std::string& path, const std::string& needle) {
  std::istringstream in(read_text(path));
  std::string line;
  for (std::size_t n = 1; std::getline(in, line); ++n) {
    if (line == needle) return n;
  }
  return 0;
}

std::string line_text(const std::string& path, std::size_t wanted) {
  std::istringstream in(read_text(path));
  std::string line;
  for (std::size_t n = 1; std::getline(in, line); ++n) {
    if (n == wanted) return line;
  }
  return {};
}

std::vector<std::string> issues(const ValidationReport& report) {
  std::vector<std::string> out;
  for (const auto& issue : report.errors) out.push_back("E " + issue.to_string());
  for (const auto& issue : report.warnings) out.push_back("W " + issue.to_string());
  return out;
}

// A dataset directory holding a long road, and a copy whose first point line carries a
// comment (read by yaml-cpp only); `edit` is applied to both dataset.yaml files.
class CentrelineReads {
 public:
  template <class Edit>
  explicit CentrelineReads(Edit&& edit) {
    for (const std::string& dir : {lifted(), full()}) {
      write_dataset(long_road_dataset(), dir);
      edit(dir + "/dataset.yaml");
    }
    const std::string yaml = full() + "/dataset.yaml";
    const std::size_t first = line_of(yaml, "  centreline:") + 1;
    replace_line(yaml, first, line_text(yaml, first) + "  # read by yaml-cpp");
  }
  [[nodiscard]] std::string lifted() const { return scratch_.file("lifted"); }
  [[nodiscard]] std::string full() const { return scratch_.file("full"); }

 private:
  ScratchDir scratch_;
};

TEST(DatasetYamlCentreline, LongCentrelineReadsBackBitForBit) {
  const CentrelineReads reads([](const std::string&) {});
  const Dataset expected = long_road_dataset();
  for (const std::string& dir : {reads.lifted(), reads.full()}) {
    const Dataset got = read_dataset(dir);
    ASSERT_TRUE(got.meta.road.has_value());
    ASSERT_EQ(got.meta.road->centreline.size(), expected.meta.road->centreline.size());
    for (std::size_t i = 0; i < expected.meta.road->centreline.size(); ++i) {
      const auto& a = expected.meta.road->centreline[i];
      const auto& b = got.meta.road->centreline[i];
      for (Eigen::Index k = 0; k < 3; ++k) {
        ASSERT_EQ(a[k], b[k]) << dir << " point " << i << " coordinate " << k;
        ASSERT_EQ(std::signbit(a[k]), std::signbit(b[k]));
      }
    }
    EXPECT_EQ(got.meta.road->lane_widths_m, expected.meta.road->lane_widths_m);
    EXPECT_EQ(got.meta.road->height_m, expected.meta.road->height_m);
    EXPECT_EQ(got.meta.provenance, expected.meta.provenance);
  }
}

// Each edit breaks the file in or around the block; both reads must give the same report
// (same files, lines, fields and messages), which must contain the expected error.
struct BrokenCase {
  const char* name;
  int point;                // index of the point line to replace (-1: none)
  const char* replacement;  // that line's new text
  const char* after_block;  // a line inserted after the last point ("" = none)
  const char* expected;     // part of an error message both reads must report
};

TEST(DatasetYamlCentreline, BrokenBlocksReportWhatTheFullReadReports) {
  const BrokenCase cases[] = {
      {"repeated point", 100, "", "", "repeats the previous centreline point"},
      {"out of range", 120, "    - [1e9, 0, 0]", "", "outside the valid range"},
      {"bad number", 150, "    - [1.5x, 0, 0]", "", "bad number"},
      {"two coordinates", 180, "    - [1, 2]", "", "expected a list of 3 numbers"},
      {"overflow", 200, "    - [1e400, 0, 0]", "", "overflows a double"},
      {"early bad number", 5, "    - [1.5x, 0, 0]", "", "bad number"},
      {"sharp turn", 220, "    - [0, 5000, 0]", "", "90 degrees"},
      {"stray indented text", -1, "", "      stray", ""},
      {"unknown road key", -1, "", "  lanes: 2", "unknown key"},
  };
  for (const BrokenCase& c : cases) {
    SCOPED_TRACE(c.name);
    const CentrelineReads reads([&](const std::string& yaml) {
      const std::size_t key = line_of(yaml, "  centreline:");
      ASSERT_GT(key, 0u);
      if (c.point >= 0) {
        const std::size_t line = key + 1 + static_cast<std::size_t>(c.point);
        // "" = a copy of the previous point's line.
        replace_line(yaml, line, *c.replacement ? c.replacement : line_text(yaml, line - 1));
      }
      if (*c.after_block) {
        const std::size_t last = key + kPoints;
        replace_line(yaml, last, line_text(yaml, last) + "\n" + c.after_block);
      }
    });
    const ValidationReport lifted = validate_dataset(reads.lifted());
    const ValidationReport full = validate_dataset(reads.full());
    // The full read's file name differs only by directory: compare from the file name on.
    auto strip = [](std::vector<std::string> lines, const std::string& dir) {
      for (auto& line : lines) {
        const auto at = line.find(dir);
        if (at != std::string::npos) line.erase(at, dir.size());
      }
      return lines;
    };
    const auto a = strip(issues(lifted), reads.lifted());
    const auto b = strip(issues(full), reads.full());
    EXPECT_EQ(a, b);
    EXPECT_FALSE(lifted.errors.empty());
    if (*c.expected) {
      bool found = false;
      for (const auto& issue : lifted.errors) {
        found = found || issue.message.find(c.expected) != std::string::npos;
      }
      EXPECT_TRUE(found) << test::dump(lifted);
    }
  }
}

TEST(DatasetYamlCentreline, OtherLayoutsOfTheSameRoadReadTheSame) {
  const Dataset expected = long_road_dataset();
  // Items at the key's own indent (YAML's compact block sequence) and a blank line inside the
  // block (the lift-out stops there and yaml-cpp reads the rest): the same points.
  const std::vector<std::pair<const char*, std::string (*)(const std::string&)>> layouts = {
      {"compact",
       [](const std::string& text) {
         std::string out;
         std::istringstream in(text);
         std::string line;
         bool in_block = false;
         while (std::getline(in, line)) {
           if (line == "  centreline:")
             in_block = true;
           else if (in_block && line.rfind("    - ", 0) != 0)
             in_block = false;
           out += (in_block && line.rfind("    - ", 0) == 0 ? line.substr(2) : line) + "\n";
         }
         return out;
       }},
      {"blank line in block",
       [](const std::string& text) {
         const auto at = text.find("\n    - ", text.find("  centreline:") + 20);
         return text.substr(0, at) + "\n" + text.substr(at);
       }},
  };
  for (const auto& [name, transform] : layouts) {
    SCOPED_TRACE(name);
    ScratchDir dir;
    write_dataset(expected, dir.str());
    const std::string yaml = dir.file("dataset.yaml");
    write_text(yaml, transform(read_text(yaml)));
    const Dataset got = read_dataset(dir.str());
    ASSERT_TRUE(got.meta.road.has_value());
    ASSERT_EQ(got.meta.road->centreline.size(), expected.meta.road->centreline.size());
    for (std::size_t i = 0; i < expected.meta.road->centreline.size(); ++i) {
      ASSERT_EQ(got.meta.road->centreline[i], expected.meta.road->centreline[i]) << i;
    }
  }
}

}  // namespace
}  // namespace tagnav::io
