#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <sstream>

#include "ranging_test_data.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/ranging/calibration.hpp"
#include "tagnav/ranging/ranging_model.hpp"

namespace tagnav::ranging {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expect_round_trip(const RangingModel& model, double r_lo, double r_hi) {
  std::stringstream text;
  model.save(text);
  EXPECT_EQ(text.str().rfind("tagnav-ranging-model 1\n", 0), 0u);
  const auto loaded = load_ranging_model(text, "memory");
  EXPECT_EQ(loaded->name(), model.name());
  for (int i = 0; i <= 200; ++i) {
    const double r = r_lo - 5.0 + (r_hi - r_lo + 10.0) * i / 200.0;
    EXPECT_TRUE(same_bits(loaded->distance(r), model.distance(r))) << r;
    EXPECT_TRUE(same_bits(loaded->sigma_distance(r), model.sigma_distance(r))) << r;
  }
  std::stringstream again;
  loaded->save(again);
  EXPECT_EQ(again.str(), text.str());
}

TEST(ModelFile, RoundTripIsBitForBit) {
  const auto set = testing::log_distance_samples(testing::song_distances(), -43.1, 2.3, 2.0, 4, 5);
  expect_round_trip(*fit_free_space(set).model, -80, -20);
  expect_round_trip(*fit_log_distance(set).model, -80, -20);
  const auto options = testing::fast_options();
  expect_round_trip(*fit_lssvm(set, options.lssvm).model, -80, -20);
  expect_round_trip(*fit_lssvm_fixed_size(set, options.fixed_size).model, -80, -20);
}

std::string error_of(const std::string& text) {
  std::istringstream in(text);
  try {
    (void)load_ranging_model(in, "bad.txt");
  } catch (const Error& e) {
    return e.issues().front().to_string();
  }
  return "no error";
}

TEST(ModelFile, MalformedFilesNameFileLineAndField) {
  EXPECT_THAT(error_of("hello\n"),
              AllOf(HasSubstr("bad.txt:1"), HasSubstr("tagnav-ranging-model")));
  EXPECT_THAT(error_of("tagnav-ranging-model 2\n"), HasSubstr("unsupported format version"));
  EXPECT_THAT(error_of("tagnav-ranging-model 1\nmodel magic\n"),
              AllOf(HasSubstr("bad.txt:2"), HasSubstr("model"), HasSubstr("unknown model")));
  EXPECT_THAT(error_of("tagnav-ranging-model 1\nmodel log-distance\nr1 abc\n"),
              AllOf(HasSubstr("bad.txt:3"), HasSubstr("r1"), HasSubstr("expected a number")));
  EXPECT_THAT(error_of("tagnav-ranging-model 1\nmodel log-distance\nr1 -40\nn -2\nsigma_rssi 1\n"
                       "min_distance 0.01\nmax_distance 100\nend\n"),
              AllOf(HasSubstr("bad.txt:8"), HasSubstr("n:")));
  EXPECT_THAT(error_of("tagnav-ranging-model 1\nmodel log-distance\nr1 -40\n"),
              AllOf(HasSubstr("bad.txt:4"), HasSubstr("unexpected end of file")));
  EXPECT_THAT(error_of("tagnav-ranging-model 1\nmodel log-distance\nr1 -40\nn 2\nsigma_rssi 1\n"
                       "min_distance 0.01\nmax_distance 100\nend\nmore\n"),
              AllOf(HasSubstr("bad.txt:9"), HasSubstr("after 'end'")));
}

TEST(ModelFile, MalformedLssvmTableIsRejected) {
  const auto set = testing::log_distance_samples(testing::song_distances(), -43.1, 2.3, 2.0, 1, 5);
  std::stringstream text;
  fit_lssvm(set, testing::fast_options().lssvm).model->save(text);
  std::string s = text.str();
  const auto pos = s.find("centres ");
  const auto eol = s.find('\n', pos);
  // The first table line loses its coefficient.
  const auto next_eol = s.find('\n', eol + 1);
  const auto space = s.find(' ', eol + 1);
  ASSERT_LT(space, next_eol);
  s.erase(space, next_eol - space);
  EXPECT_THAT(error_of(s), AllOf(HasSubstr("bad.txt:14"), HasSubstr("centre")));
}

TEST(ModelFile, MissingFileIsAnError) {
  EXPECT_THAT([] { (void)load_ranging_model_file("/nonexistent/model.txt"); },
              ::testing::ThrowsMessage<Error>(HasSubstr("cannot open")));
}

}  // namespace
}  // namespace tagnav::ranging
