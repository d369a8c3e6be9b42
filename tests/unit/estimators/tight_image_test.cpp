// Tests of the `tight` image law (tight_image.hpp) and the self-calibration fits
// (tight_calibration.hpp): hand-worked ray sums, the Jacobian against central differences,
// and the recovery of known coefficients from synthetic readings.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <vector>

#include "tagnav/core/error.hpp"
#include "tagnav/estimators/tight_calibration.hpp"
#include "tagnav/estimators/tight_image.hpp"

namespace tagnav::estimators::tight {
namespace {

// Sums of a few rays in double: ~1e-12 dB agreement; 1e-9 leaves room for the log.
constexpr double kHandTolDb = 1e-9;
constexpr double kSpeedOfLight = 299792458.0;

ImageLaw tunnel_law() {
  ImageLaw law;
  law.width_m = 7.0;
  law.height_m = 5.0;
  law.wall_reflection = -0.6;
  law.floor_reflection = -0.4;
  law.ceiling_reflection = -0.6;
  law.max_order = 3;
  law.frequency_hz = 312e6;
  law.r1 = -70.0;
  return law;
}

TEST(TightImage, DirectRayAloneIsFreeSpace) {
  ImageLaw law = tunnel_law();
  law.width_m = 0.0;
  law.height_m = 0.0;
  law.max_order = 0;
  // The link spans 1.5 m across and 0.5 m up, so every distance here has an along-track part.
  for (double d : {1.7, 3.0, 27.0}) {
    const ImageValue v = evaluate_image(law, -68.0, d, {1.0, 0.0, -0.5, 0.5});
    EXPECT_NEAR(v.h, -68.0 - 20.0 * std::log10(d), kHandTolDb) << d;
    EXPECT_NEAR(v.dh_dd, -20.0 / (std::numbers::ln10 * d), 1e-9) << d;
  }
}

TEST(TightImage, TwoRayGroundByHand) {
  ImageLaw law = tunnel_law();
  law.width_m = 0.0;
  law.height_m = 0.0;
  law.max_order = 1;
  const double ht = 0.3;
  const double ha = 0.5;
  const double s = 6.0;
  const double d = std::sqrt(s * s + (ha - ht) * (ha - ht));
  const double d2 = std::sqrt(s * s + (ha + ht) * (ha + ht));
  const double k = 2.0 * std::numbers::pi * law.frequency_hz / kSpeedOfLight;
  const std::complex<double> field =
      std::polar(1.0 / d, -k * d) + law.floor_reflection * std::polar(1.0 / d2, -k * d2);
  const ImageValue v = evaluate_image(law, -70.0, d, {0.0, ht, 0.0, ha});
  EXPECT_NEAR(v.h, -70.0 + 20.0 * std::log10(std::abs(field)), kHandTolDb);
}

TEST(TightImage, UnitsPerDbScalesTheShape) {
  ImageLaw law = tunnel_law();
  const ImageValue dbm = evaluate_image(law, 0.0, 8.0, {-3.5, 0.0, 1.0, 0.5});
  law.units_per_db = 4.25;
  const ImageValue scaled = evaluate_image(law, 170.0, 8.0, {-3.5, 0.0, 1.0, 0.5});
  EXPECT_NEAR(scaled.h, 170.0 + 4.25 * dbm.h, 1e-9);
}

TEST(TightImage, JacobianMatchesCentralDifferences) {
  const ImageLaw law = tunnel_law();
  ImageReading reading;
  reading.reading.p_tag_enu = Eigen::Vector3d(9.0, -3.5, 0.0);
  reading.reading.p_antenna_body = Eigen::Vector3d(1.75, 0.75, 0.5);
  reading.reading.r1 = -71.0;
  reading.tag_offset_m = -3.5;
  reading.frame.origin = Eigen::Vector2d(2.0, 0.0);
  reading.frame.normal = Eigen::Vector2d(0.0, 1.0);
  // Step 1e-6 m: the field varies on the scale of λ/2π ≈ 0.15 m, so truncation is ~1e-11;
  // round-off of h (~70) / 1e-6 gives ~1e-8 dB/m; tolerance relative to |H| ~ 1..30 dB/m.
  constexpr double kStep = 1e-6;
  constexpr double kTol = 1e-5;
  int checked = 0;
  for (double pe : {0.3, 1.1, 4.7, 7.9}) {
    for (double yaw : {0.05, -0.2, std::numbers::pi - 0.01}) {
      State x = State::Zero();
      x(kPe) = pe;
      x(kPn) = -1.2;
      x(kYaw) = yaw;
      const ScalarPrediction p = predict_rssi_image(x, reading, law);
      for (int i : {kPe, kPn, kYaw}) {
        State plus = x;
        State minus = x;
        plus(i) += kStep;
        minus(i) -= kStep;
        const double numeric = (predict_rssi_image(plus, reading, law).value -
                                predict_rssi_image(minus, reading, law).value) /
                               (2.0 * kStep);
        EXPECT_NEAR(p.H(i), numeric, kTol * std::max(1.0, std::abs(numeric)))
            << "pe " << pe << " yaw " << yaw << " state " << i;
        ++checked;
      }
      EXPECT_EQ(p.H(kSpeed), 0.0);
    }
  }
  EXPECT_EQ(checked, 36);
}

TEST(TightImage, ValidateNamesTheField) {
  ImageLaw law = tunnel_law();
  law.frequency_hz = 0.0;
  EXPECT_THROW(law.validate(), Error);
  law = tunnel_law();
  law.wall_reflection = 1.5;
  try {
    law.validate();
    FAIL() << "expected an Error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("image.wall_reflection"), std::string::npos);
  }
  EXPECT_NO_THROW(tunnel_law().validate());
}

// Readings of a car driving the demo tunnel's geometry past tags on the floor at the edges
// and on the lane line, with Gaussian noise of `sigma_db`.
std::vector<CalibrationPair> synthetic_pairs(const ImageLaw& law, double sigma_db, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma_db);
  std::uniform_real_distribution<double> along(-25.0, 25.0);
  std::uniform_real_distribution<double> lateral(-2.5, 2.5);
  std::vector<CalibrationPair> pairs;
  for (int i = 0; i < 4000; ++i) {
    CalibrationPair q;
    q.link.tag_offset_m = (i % 3 - 1) * 3.5;
    q.link.tag_height_m = 0.0;
    q.link.antenna_offset_m = lateral(rng);
    q.link.antenna_height_m = 0.5;
    const double s = along(rng);
    const double dy = q.link.antenna_offset_m - q.link.tag_offset_m;
    q.distance_m = std::sqrt(s * s + dy * dy + 0.25);
    q.rssi = evaluate_image(law, law.r1, q.distance_m, q.link).h + noise(rng);
    pairs.push_back(q);
  }
  return pairs;
}

TEST(TightCalibration, ImageFitRecoversTheCoefficients) {
  const ImageLaw truth = tunnel_law();
  const std::vector<CalibrationPair> pairs = synthetic_pairs(truth, 3.0, 7);
  ImageLaw fitted = truth;
  fitted.r1 = -60.0;
  fitted.wall_reflection = fitted.floor_reflection = fitted.ceiling_reflection = -0.1;
  // 1500 of the 4000 readings: enough for 0.1 on the coefficients, fast under sanitizers.
  const CalibrationFit fit = fit_image(pairs, fitted, 1500);
  ASSERT_TRUE(fit.ok);
  // 1500 readings at 3 dB: the predicted RSSI must come back to within a fraction of the
  // noise over the sample (the coefficients themselves trade off: a tag on the floor sees
  // the floor as a factor (1 + Γf) on r1).
  double ss = 0.0;
  for (const CalibrationPair& q : pairs) {
    const double e = evaluate_image(fitted, fitted.r1, q.distance_m, q.link).h -
                     evaluate_image(truth, truth.r1, q.distance_m, q.link).h;
    ss += e * e;
  }
  const double rms_db = std::sqrt(ss / static_cast<double>(pairs.size()));
  EXPECT_LT(rms_db, 0.5) << "r1 " << fitted.r1 << " walls " << fitted.wall_reflection << " floor "
                         << fitted.floor_reflection << " ceiling " << fitted.ceiling_reflection;
  EXPECT_NEAR(fit.sigma, 3.0, 0.3);
  EXPECT_NEAR(fitted.wall_reflection, truth.wall_reflection, 0.1);
  EXPECT_NEAR(fitted.ceiling_reflection, truth.ceiling_reflection, 0.1);
}

TEST(TightCalibration, LogDistanceFitIsExactOnALogLinearLaw) {
  std::vector<CalibrationPair> pairs;
  for (int i = 1; i <= 100; ++i) {
    CalibrationPair q;
    q.distance_m = 0.3 * i;
    q.r1_offset = (i % 2) * 1.5;
    q.rssi = -75.0 + q.r1_offset - 10.0 * 1.7 * std::log10(q.distance_m);
    pairs.push_back(q);
  }
  RssiLaw law;
  const CalibrationFit fit = fit_log_distance(pairs, law);
  ASSERT_TRUE(fit.ok);
  EXPECT_NEAR(law.r1, -75.0, 1e-9);
  EXPECT_NEAR(law.exponent, 1.7, 1e-9);
  EXPECT_NEAR(fit.sigma, 0.0, 1e-9);
  pairs.resize(kMinCalibrationPairs - 1);
  RssiLaw untouched;
  EXPECT_FALSE(fit_log_distance(pairs, untouched).ok);
  EXPECT_EQ(untouched.r1, RssiLaw{}.r1);
}

}  // namespace
}  // namespace tagnav::estimators::tight
