// The library's one number and field reader (tagnav/io/text_fields.hpp): what is a number,
// how lines and fields are taken apart, and that the dataset reader's fast row pass
// (scan_double where the field stands) reads exactly what the strict path reads.

#include "tagnav/io/text_fields.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "io_test_util.hpp"
#include "tagnav/io/dataset_io.hpp"

namespace tagnav::io {
namespace {

using ::testing::ElementsAre;
using text::NumberStatus;

NumberStatus status_of(std::string_view field) {
  double value = 0.0;
  return text::parse_double(field, value);
}

double value_of(std::string_view field) {
  double value = 0.0;
  EXPECT_EQ(text::parse_double(field, value), NumberStatus::kOk) << field;
  return value;
}

TEST(TextNumbers, DecimalFormsWithOptionalPlusAndBlanks) {
  EXPECT_EQ(value_of("12"), 12.0);
  EXPECT_EQ(value_of("-0.5"), -0.5);
  EXPECT_EQ(value_of(".5"), 0.5);
  EXPECT_EQ(value_of("5."), 5.0);
  EXPECT_EQ(value_of("1e-3"), 1e-3);
  EXPECT_EQ(value_of("2.5E+2"), 250.0);
  EXPECT_EQ(value_of("+1.5"), 1.5);
  EXPECT_EQ(value_of(" \t2 "), 2.0);
  EXPECT_EQ(value_of("0.30000000000000004"), 0.30000000000000004);
}

TEST(TextNumbers, EachKindOfBadFieldHasItsOwnStatus) {
  EXPECT_EQ(status_of(""), NumberStatus::kEmpty);
  EXPECT_EQ(status_of(" \t "), NumberStatus::kEmpty);
  for (const char* bad : {"0.1x", "++4", "+-1", "-", "+", ".", "e5", "1 2", "0x10", "1,5", "abc"}) {
    EXPECT_EQ(status_of(bad), NumberStatus::kBad) << bad;
  }
  for (const char* non_finite : {"nan", "-nan", "inf", "-inf", "infinity"}) {
    EXPECT_EQ(status_of(non_finite), NumberStatus::kNonFinite) << non_finite;
  }
  EXPECT_EQ(status_of("1e400"), NumberStatus::kOutOfRange);
  EXPECT_EQ(status_of("-1e400"), NumberStatus::kOutOfRange);
}

TEST(TextNumbers, IntegersSignedAndUnsigned) {
  std::int64_t i = 0;
  EXPECT_EQ(text::parse_int("-3", i), NumberStatus::kOk);
  EXPECT_EQ(i, -3);
  EXPECT_EQ(text::parse_int("+7", i), NumberStatus::kOk);
  EXPECT_EQ(i, 7);
  EXPECT_EQ(text::parse_int("9223372036854775808", i), NumberStatus::kOutOfRange);
  EXPECT_EQ(text::parse_int("1.0", i), NumberStatus::kBad);
  EXPECT_EQ(text::parse_int(" ", i), NumberStatus::kEmpty);
  std::uint64_t u = 0;
  EXPECT_EQ(text::parse_uint("18446744073709551615", u), NumberStatus::kOk);
  EXPECT_EQ(u, 18446744073709551615ULL);
  EXPECT_EQ(text::parse_uint("18446744073709551616", u), NumberStatus::kOutOfRange);
  EXPECT_EQ(text::parse_uint("-1", u), NumberStatus::kBad);
}

// The fast path's contract: whatever it accepts, parse_double accepts with the same bits; and
// it accepts every field parse_double accepts that has no '+' and no blanks.
void expect_scan_agrees(const std::string& field) {
  const std::string row = field + ",9";
  double fast = 0.0;
  const char* end = text::scan_double(row.data(), row.data() + row.size(), ',', fast);
  double strict = 0.0;
  const NumberStatus status = text::parse_double(field, strict);
  const bool plain = field.find_first_of("+ \t") == std::string::npos;
  if (end != nullptr) {
    EXPECT_EQ(status, NumberStatus::kOk) << field;
    EXPECT_EQ(end, row.data() + field.size()) << field;
    EXPECT_EQ(std::bit_cast<std::uint64_t>(fast), std::bit_cast<std::uint64_t>(strict)) << field;
  } else {
    EXPECT_FALSE(status == NumberStatus::kOk && plain) << field;
  }
}

TEST(TextNumbers, ScanDoubleAgreesWithTheStrictParser) {
  const std::string tricky =
      "0|-0|12|-0.5|.5|5.|1e-3|1E3|1e|1e+|2.5e+2|+1.5| 1|1 |0.1x|nan|-nan|inf|-inf|1e400|"
      "-1e-400||-|.|0x1p3|18446744073709551616|4.9e-324|1.7976931348623157e308";
  text::split(tricky, '|', [](const text::Field& field) {
    // split trims, so the fields with blanks are checked separately below.
    expect_scan_agrees(std::string(field.text));
  });
  for (const char* field : {" 1", "1 ", "\t2"}) {
    expect_scan_agrees(field);
  }
  std::mt19937_64 rng(11);  // fixed seed
  std::uniform_int_distribution<std::uint64_t> bits;
  std::array<char, 64> buffer{};
  for (int i = 0; i < 20000; ++i) {
    const double value = std::bit_cast<double>(bits(rng));
    if (!std::isfinite(value)) continue;
    expect_scan_agrees(text::format_double(value));
    const double scaled = std::ldexp(std::fabs(value) / (1.0 + std::fabs(value)), i % 60 - 30);
    for (const char* format : {"%.6f", "%.17g", "%.3e"}) {
      std::snprintf(buffer.data(), buffer.size(), format, scaled);
      expect_scan_agrees(buffer.data());
    }
  }
}

TEST(TextFields, SplitGivesTrimmedFieldsWithIndexAndOffset) {
  std::vector<text::Field> fields;
  const std::size_t count =
      text::split(" a ,b,,\tc", ',', [&](const text::Field& f) { fields.push_back(f); });
  ASSERT_EQ(count, 4u);
  ASSERT_EQ(fields.size(), 4u);
  EXPECT_EQ(fields[0].text, "a");
  EXPECT_EQ(fields[0].offset, 0u);
  EXPECT_EQ(fields[1].text, "b");
  EXPECT_EQ(fields[1].offset, 4u);
  EXPECT_EQ(fields[2].text, "");
  EXPECT_EQ(fields[3].text, "c");
  EXPECT_EQ(fields[3].index, 3u);
  EXPECT_EQ(fields[3].offset, 7u);
  EXPECT_EQ(text::split("", ',', [](const text::Field&) {}), 1u);
  EXPECT_EQ(text::split("1,", ',', [](const text::Field&) {}), 2u);
}

TEST(TextFields, SplitBlanksGivesTokens) {
  std::vector<std::string> tokens;
  std::vector<std::size_t> offsets;
  const auto collect = [&](const text::Field& f) {
    tokens.emplace_back(f.text);
    offsets.push_back(f.offset);
  };
  EXPECT_EQ(text::split_blanks("  key \t 1.5\r", collect), 2u);
  EXPECT_THAT(tokens, ElementsAre("key", "1.5"));
  EXPECT_THAT(offsets, ElementsAre(2u, 8u));
  EXPECT_EQ(text::split_blanks(" \t ", [](const text::Field&) {}), 0u);
}

TEST(TextLines, BomCrBlankAndCommentLinesAndTheLastLine) {
  const std::string content = "\xEF\xBB\xBFh1,h2\r\n\n  # note\n\t\r\n1,2\r\n3,4";
  text::LineScanner lines(content);
  std::string_view line;
  ASSERT_TRUE(lines.next(line));
  EXPECT_EQ(line, "h1,h2");
  EXPECT_EQ(lines.line(), 1u);
  EXPECT_TRUE(lines.terminated());
  ASSERT_TRUE(lines.next(line));
  EXPECT_EQ(line, "1,2");
  EXPECT_EQ(lines.line(), 5u);
  ASSERT_TRUE(lines.next(line));
  EXPECT_EQ(line, "3,4");
  EXPECT_EQ(lines.line(), 6u);
  EXPECT_FALSE(lines.terminated());
  EXPECT_FALSE(lines.next(line));
}

TEST(TextQuote, EscapesAndCuts) {
  EXPECT_EQ(text::quote("ab"), "'ab'");
  EXPECT_EQ(text::quote("a'\x01"), "'a\\x27\\x01'");
  EXPECT_EQ(text::quote(std::string(50, 'x')), "'" + std::string(40, 'x') + "...'");
}

// GIVEN wheel.csv rows whose numbers are spelt so that some take the fast row pass and some the
// strict path (blanks, '+', exponents, CRLF) WHEN read THEN every row reads the value of its
// plain spelling.
TEST(TextFields, DatasetRowsReadTheSameValueWhicheverPathTheyTake) {
  test::ScratchDir dir;
  write_dataset(test::example_dataset(), dir.str());
  test::write_text(dir.file("wheel.csv"),
                   "t,speed\n"
                   "0.5,1.25\n"
                   " 0.6 ,+1.25\n"
                   "0.7,\t125e-2\r\n"
                   "+0.8 , 1.2500 \n"
                   ".9,0.0125E2\n");
  const Dataset dataset = read_dataset(dir.str());
  ASSERT_EQ(dataset.wheel.size(), 5u);
  const std::array<double, 5> times{0.5, 0.6, 0.7, 0.8, 0.9};
  for (std::size_t i = 0; i < times.size(); ++i) {
    EXPECT_EQ(dataset.wheel[i].t, times[i]) << i;
    EXPECT_EQ(dataset.wheel[i].speed, 1.25) << i;
  }
}

}  // namespace
}  // namespace tagnav::io
