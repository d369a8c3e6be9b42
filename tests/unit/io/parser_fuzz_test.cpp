// Fuzz-style robustness: arbitrary and mutated bytes in every dataset file are reported as
// errors or warnings, never a crash, hang or exception (SPEC §7). Fixed seeds: reproducible.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <random>
#include <string>

#include "io_test_util.hpp"
#include "tagnav/io/dataset_io.hpp"

namespace tagnav::io {
namespace {

const std::array<const char*, 7> kFiles{"dataset.yaml", "tags.csv",    "rfid.csv",       "imu.csv",
                                        "wheel.csv",    "compass.csv", "groundtruth.csv"};

std::string random_bytes(std::mt19937_64& rng, std::size_t size) {
  std::uniform_int_distribution<int> byte(0, 255);
  std::string text(size, '\0');
  for (auto& c : text) c = static_cast<char>(byte(rng));
  return text;
}

// Bytes that look like CSV/YAML often enough to reach the deeper checks.
std::string random_structured(std::mt19937_64& rng, std::size_t size) {
  static constexpr std::string_view kAlphabet = "0123456789.,-+eE#\n\r\t :[]{}nainf_xyz";
  std::uniform_int_distribution<std::size_t> pick(0, kAlphabet.size() - 1);
  std::string text(size, '\0');
  for (auto& c : text) c = kAlphabet[pick(rng)];
  return text;
}

void mutate(std::mt19937_64& rng, std::string& text) {
  if (text.empty()) return;
  std::uniform_int_distribution<std::size_t> where(0, text.size() - 1);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_int_distribution<int> op(0, 3);
  for (int i = 0; i < 8; ++i) {
    const std::size_t at = where(rng) % text.size();
    switch (op(rng)) {
      case 0:
        text[at] = static_cast<char>(byte(rng));
        break;
      case 1:
        text.erase(at, 1);
        break;
      case 2:
        text.insert(at, 1, static_cast<char>(byte(rng)));
        break;
      default:
        text.insert(at, text.substr(at, 16));
        break;
    }
    if (text.empty()) return;
  }
}

// Validation must answer with a report; an escaping exception fails the test.
ValidationReport validate_no_throw(const std::string& dir) {
  ValidationReport report;
  EXPECT_NO_THROW(report = validate_dataset(dir));
  return report;
}

TEST(ParserFuzz, RandomBytesInEveryFileAreReportedNotFatal) {
  std::mt19937_64 rng(1234567);
  test::ScratchDir dir;
  constexpr int kRounds = 40;
  for (int round = 0; round < kRounds; ++round) {
    write_dataset(test::example_dataset(), dir.str());
    const char* victim = kFiles[static_cast<std::size_t>(round) % kFiles.size()];
    const std::size_t size = 1 + static_cast<std::size_t>(round) * 97;
    test::write_text(dir.file(victim),
                     round % 2 == 0 ? random_bytes(rng, size) : random_structured(rng, size));
    const ValidationReport report = validate_no_throw(dir.str());
    // Random text almost never forms a valid file; if it does, nothing may be lost silently:
    // either an error or warning names the victim, or it parsed fine.
    bool named = false;
    for (const auto& issue : report.errors) named = named || issue.where.file.ends_with(victim);
    for (const auto& issue : report.warnings) named = named || issue.where.file.ends_with(victim);
    EXPECT_TRUE(named) << "round " << round << " file " << victim << "\n" << test::dump(report);
  }
}

TEST(ParserFuzz, MutatedValidFilesNeverCrash) {
  std::mt19937_64 rng(7654321);
  test::ScratchDir dir;
  write_dataset(test::example_dataset(), dir.str());
  std::array<std::string, kFiles.size()> originals;
  for (std::size_t i = 0; i < kFiles.size(); ++i)
    originals[i] = test::read_text(dir.file(kFiles[i]));
  constexpr int kRounds = 150;
  int with_errors = 0;
  for (int round = 0; round < kRounds; ++round) {
    const std::size_t victim = static_cast<std::size_t>(round) % kFiles.size();
    std::string text = originals[victim];
    mutate(rng, text);
    test::write_text(dir.file(kFiles[victim]), text);
    const ValidationReport report = validate_no_throw(dir.str());
    if (!report.ok()) ++with_errors;
    test::write_text(dir.file(kFiles[victim]), originals[victim]);
  }
  // 8 random byte edits break a file most of the time; a fuzzer that never finds an error
  // would be testing nothing.
  EXPECT_GT(with_errors, kRounds / 2);
}

TEST(ParserFuzz, MutatedVersion2FilesNeverCrash) {
  // The format-v2 readers (ranges.csv, gnss.csv with its per-row height rule, odometry.csv)
  // and the position-only ground truth (derivation on whatever rows survive).
  const std::array<const char*, 4> files{"ranges.csv", "gnss.csv", "odometry.csv",
                                         "groundtruth.csv"};
  std::mt19937_64 rng(24681357);
  test::ScratchDir dir;
  write_dataset(test::example_v2_dataset(), dir.str());
  test::write_text(dir.file("groundtruth.csv"),
                   "t,x,y,z\n0,0,0,0\n0.1,1,0,0\n0.2,2,0.5,0\n0.3,2,0.5,0\n5,3,1,0\n");
  std::array<std::string, files.size()> originals;
  for (std::size_t i = 0; i < files.size(); ++i) originals[i] = test::read_text(dir.file(files[i]));
  constexpr int kRounds = 120;
  int with_errors = 0;
  for (int round = 0; round < kRounds; ++round) {
    const std::size_t victim = static_cast<std::size_t>(round) % files.size();
    std::string text = originals[victim];
    mutate(rng, text);
    test::write_text(dir.file(files[victim]), text);
    const ValidationReport report = validate_no_throw(dir.str());
    if (!report.ok()) ++with_errors;
    test::write_text(dir.file(files[victim]), originals[victim]);
  }
  EXPECT_GT(with_errors, kRounds / 2);
}

TEST(ParserFuzz, DeeplyNestedYamlIsAnError) {
  test::ScratchDir dir;
  test::write_text(dir.file("dataset.yaml"), std::string(5000, '[') + std::string(5000, ']'));
  const ValidationReport report = validate_no_throw(dir.str());
  EXPECT_FALSE(report.ok());
}

TEST(ParserFuzz, HugeLineWithoutNewline) {
  test::ScratchDir dir;
  write_dataset(test::example_dataset(), dir.str());
  test::write_text(dir.file("imu.csv"), "t,ax,ay,az,gx,gy,gz\n" + std::string(1 << 20, '9'));
  const ValidationReport report = validate_no_throw(dir.str());
  EXPECT_THAT(report.errors,
              ::testing::Contains(test::IssueAt("imu.csv", 2, "", "expected 7 fields")));
  EXPECT_THAT(report.errors, ::testing::Contains(test::IssueAt("imu.csv", 2, "", "truncated")));
}

}  // namespace
}  // namespace tagnav::io
