// Tests of the `tight` image law (tight_image.hpp) and the law fits (tight_calibration.hpp):
// hand-worked ray sums, the Jacobian against central differences, the recovery of known
// coefficients from synthetic readings, the survey pairing by hand and the law choice.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "tagnav/core/error.hpp"
#include "tagnav/estimators/tight.hpp"
#include "tagnav/estimators/tight_calibration.hpp"
#include "tagnav/estimators/tight_image.hpp"
#include "tagnav/geo/road.hpp"
#include "tagnav/site/tag_database.hpp"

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

TEST(TightImage, FringeAveragingWithAVanishingCovarianceIsTheCoherentLaw) {
  // GIVEN the tunnel law and links at several separations WHEN the averaged law is taken
  // over a covariance of 1e-14 m² THEN value and slopes are the coherent law's.
  const ImageLaw law = tunnel_law();
  int checked = 0;
  for (double d : {1.2, 4.0, 9.5, 23.0}) {
    for (double antenna_y : {-2.5, 0.4}) {
      ImageLink link{-3.5, 0.0, antenna_y, 0.5};
      const ImageValue coherent = evaluate_image(law, -70.0, d, link);
      link.position_covariance = 1e-14 * Eigen::Matrix2d::Identity();
      const ImageValue averaged = evaluate_image(law, -70.0, d, link);
      EXPECT_NEAR(averaged.h, coherent.h, 1e-6) << d;
      EXPECT_NEAR(averaged.dh_dd, coherent.dh_dd, 1e-5 * std::max(1.0, std::abs(coherent.dh_dd)));
      EXPECT_NEAR(averaged.dh_doffset, coherent.dh_doffset,
                  1e-5 * std::max(1.0, std::abs(coherent.dh_doffset)));
      ++checked;
    }
  }
  EXPECT_EQ(checked, 8);
}

TEST(TightImage, FringeAveragingOverAWideCovarianceIsThePowerSum) {
  // GIVEN walls only (width 7 m, order 1: the direct ray and one image in each wall, no floor
  // or ceiling) WHEN averaged over σ = 100 m (every pair's phase difference spread over many
  // cycles: the direct ray and the near wall's image differ in direction by only 0.11 rad
  // here, so σ = 5 m still leaves ρ ≈ 0.002 between them) THEN h is the power sum r1 + 10 log10 Σ
  // (g_i / L_i)², by hand, with its slopes.
  ImageLaw law = tunnel_law();
  law.height_m = 0.0;
  law.floor_reflection = 0.0;
  law.max_order = 1;
  const double w = law.width_m;
  const double tag_y = -3.0;
  const double antenna_y = 1.0;
  const double dz = 0.5;
  const double ds = 6.0;
  const double dy0 = antenna_y - tag_y;
  const double d = std::sqrt(ds * ds + dy0 * dy0 + dz * dz);
  // Images across the walls at ±w/2: y_t (gain 1), −w − y_t and w − y_t (gain Γ each).
  const std::vector<std::pair<double, double>> images{
      {tag_y, 1.0}, {-w - tag_y, law.wall_reflection}, {w - tag_y, law.wall_reflection}};
  double q = 0.0;
  double dq_dd = 0.0;
  double dq_dy = 0.0;
  for (const auto& [y, gain] : images) {
    const double dy = antenna_y - y;
    const double length = std::sqrt(ds * ds + dy * dy + dz * dz);
    q += gain * gain / (length * length);
    // ∂(g²/L²)/∂L = −2 g² / L³; ∂L/∂d = d / L, ∂L/∂y_a = (dy − dy0) / L with d held.
    dq_dd += -2.0 * gain * gain / std::pow(length, 3) * (d / length);
    dq_dy += -2.0 * gain * gain / std::pow(length, 3) * ((dy - dy0) / length);
  }
  ImageLink link{tag_y, 1.0, antenna_y, 1.0 + dz};
  link.position_covariance = 1e4 * Eigen::Matrix2d::Identity();
  const ImageValue v = evaluate_image(law, -70.0, d, link);
  EXPECT_NEAR(v.h, -70.0 + 10.0 * std::log10(q), kHandTolDb);
  EXPECT_NEAR(v.dh_dd, 10.0 / std::numbers::ln10 * dq_dd / q, 1e-9);
  EXPECT_NEAR(v.dh_doffset, 10.0 / std::numbers::ln10 * dq_dy / q, 1e-9);
  // Between the two limits the cross terms fade: the fringes' depth shrinks.
  link.position_covariance.setZero();
  const ImageValue coherent = evaluate_image(law, -70.0, d, link);
  link.position_covariance = 0.01 * Eigen::Matrix2d::Identity();
  const ImageValue partial = evaluate_image(law, -70.0, d, link);
  EXPECT_LT(std::abs(partial.h - v.h), std::abs(coherent.h - v.h));
}

// The rays of a link in a tunnel with walls and a floor (width 7 m, order 1, no ceiling: 3
// lateral × 2 vertical images), by hand: amplitude a = g / L, phase k L, their slopes along
// the two link coordinates (∂L/∂d = d / L, ∂L/∂y_a = (dy − dy0) / L, d held) and the phase
// gradient g = k (s, dy) / L in road axes.
struct HandRay {
  double a, phase, da_d, da_y, dphase_d, dphase_y;
  Eigen::Vector2d g;
};

struct HandLink {
  ImageLaw law;
  ImageLink link;
  double d = 0.0;  // 3-D distance of the direct ray
  std::vector<HandRay> rays;
};

HandLink walls_and_floor_link() {
  HandLink out;
  out.law = tunnel_law();
  out.law.height_m = 0.0;
  out.law.max_order = 1;
  const double w = out.law.width_m;
  const double k = 2.0 * std::numbers::pi * out.law.frequency_hz / kSpeedOfLight;
  const double tag_y = -3.0;
  const double tag_z = 1.0;
  const double antenna_y = 1.0;
  const double antenna_z = 1.5;
  const double ds = 6.0;
  const double dy0 = antenna_y - tag_y;
  const double dz0 = antenna_z - tag_z;
  out.d = std::sqrt(ds * ds + dy0 * dy0 + dz0 * dz0);
  out.link = ImageLink{tag_y, tag_z, antenna_y, antenna_z};
  for (const auto& [y, gain_y] :
       std::vector<std::pair<double, double>>{{tag_y, 1.0},
                                              {-w - tag_y, out.law.wall_reflection},
                                              {w - tag_y, out.law.wall_reflection}}) {
    for (const auto& [z, gain_z] :
         std::vector<std::pair<double, double>>{{tag_z, 1.0}, {-tag_z, out.law.floor_reflection}}) {
      const double dy = antenna_y - y;
      const double dz = antenna_z - z;
      const double length = std::sqrt(ds * ds + dy * dy + dz * dz);
      const double a = gain_y * gain_z / length;
      const double dl_dd = out.d / length;
      const double dl_dy = (dy - dy0) / length;
      out.rays.push_back({a, k * length, -a / length * dl_dd, -a / length * dl_dy, k * dl_dd,
                          k * dl_dy, Eigen::Vector2d(k * ds / length, k * dy / length)});
    }
  }
  return out;
}

double coherence(const HandRay& ri, const HandRay& rj, const Eigen::Matrix2d& sigma) {
  const Eigen::Vector2d v = ri.g - rj.g;
  return std::exp(-0.5 * v.dot(sigma * v));
}

TEST(TightImage, FringeAveragingBetweenTheLimitsIsThePairSumByHand) {
  // GIVEN walls and a floor (6 rays, 15 pairs) and a covariance between the limits with a
  // cross term (σ_s 0.3 m, σ_y 0.1 m, correlation 0.5) WHEN the averaged law is evaluated THEN
  // it is the pair sum Q = Σ_ij a_i a_j ρ_ij cos(k (L_i − L_j)), ρ_ij = exp(−½ (g_i − g_j)ᵀ Σ
  // (g_i − g_j)), written here with std::exp and std::cos, with its slopes (ρ held).
  HandLink hand = walls_and_floor_link();
  ASSERT_EQ(hand.rays.size(), 6U);
  Eigen::Matrix2d sigma;
  sigma << 0.09, 0.5 * 0.3 * 0.1, 0.5 * 0.3 * 0.1, 0.01;
  double q = 0.0;
  double dq_dd = 0.0;
  double dq_dy = 0.0;
  for (const HandRay& ri : hand.rays) {
    for (const HandRay& rj : hand.rays) {
      const double rho = coherence(ri, rj, sigma);
      const double c = std::cos(ri.phase - rj.phase);
      const double s = std::sin(ri.phase - rj.phase);
      q += ri.a * rj.a * rho * c;
      dq_dd += rho * ((ri.da_d * rj.a + ri.a * rj.da_d) * c -
                      ri.a * rj.a * (ri.dphase_d - rj.dphase_d) * s);
      dq_dy += rho * ((ri.da_y * rj.a + ri.a * rj.da_y) * c -
                      ri.a * rj.a * (ri.dphase_y - rj.dphase_y) * s);
    }
  }
  ImageLink link = hand.link;
  link.position_covariance = sigma;
  const ImageValue v = evaluate_image(hand.law, -70.0, hand.d, link);
  EXPECT_NEAR(v.h, -70.0 + 10.0 * std::log10(q), kHandTolDb);
  EXPECT_NEAR(v.dh_dd, 10.0 / std::numbers::ln10 * dq_dd / q, 1e-9);
  EXPECT_NEAR(v.dh_doffset, 10.0 / std::numbers::ln10 * dq_dy / q, 1e-9);
  EXPECT_EQ(v.fringe_variance, 0.0);  // not asked for
  // Between the limits indeed: neither the coherent law nor the power sum.
  link.position_covariance.setZero();
  EXPECT_GT(std::abs(evaluate_image(hand.law, -70.0, hand.d, link).h - v.h), 0.01);
  link.position_covariance = 1e4 * Eigen::Matrix2d::Identity();
  EXPECT_GT(std::abs(evaluate_image(hand.law, -70.0, hand.d, link).h - v.h), 0.01);
}

TEST(TightImage, FringeVarianceIsTheDiffusePartsRicianSpreadByHand) {
  // GIVEN the 6-ray link and covariances from none to wide WHEN the fringe variance is asked
  // for THEN it is (10 / ln 10)² D (2S + D) / Q², S = |Σ_i ρ_i,0 a_i e^{jφ_i}|² the power
  // coherent with the strongest ray (the direct one, i = 0), D = Q − S, by hand; 0 for the
  // coherent law; it grows with the covariance; and it stays below the Rayleigh cap (5.57 dB)².
  HandLink hand = walls_and_floor_link();
  const HandRay& direct = hand.rays.front();
  for (const HandRay& ray : hand.rays) ASSERT_LE(std::abs(ray.a), std::abs(direct.a));
  ImageLink link = hand.link;
  link.fringe_variance = true;
  EXPECT_EQ(evaluate_image(hand.law, -70.0, hand.d, link).fringe_variance, 0.0);
  const double scale = 10.0 / std::numbers::ln10;
  double previous = 0.0;
  int checked = 0;
  for (double sigma_s : {0.01, 0.05, 0.1, 0.3, 1.0}) {
    Eigen::Matrix2d sigma;
    sigma << sigma_s * sigma_s, 0.0, 0.0, 0.01;
    double q = 0.0;
    std::complex<double> coherent(0.0, 0.0);
    for (const HandRay& ri : hand.rays) {
      for (const HandRay& rj : hand.rays) {
        q += ri.a * rj.a * coherence(ri, rj, sigma) * std::cos(ri.phase - rj.phase);
      }
      coherent += coherence(ri, direct, sigma) * std::polar(ri.a, ri.phase);
    }
    const double specular = std::norm(coherent);
    const double diffuse = q - specular;
    ASSERT_GE(diffuse, -1e-15) << sigma_s;
    link.position_covariance = sigma;
    const ImageValue v = evaluate_image(hand.law, -70.0, hand.d, link);
    const double expected = scale * scale * diffuse * (2.0 * specular + diffuse) / (q * q);
    // The law's coherences are its polynomial 2^t (exp2_non_positive: 5e-9 relative), and D
    // is a difference of powers near each other: 1e-8 relative.
    EXPECT_NEAR(v.fringe_variance, std::min(expected, 5.57 * 5.57), 1e-8 * (1.0 + expected))
        << sigma_s;
    EXPECT_GE(v.fringe_variance, previous) << sigma_s;
    previous = v.fringe_variance;
    ++checked;
  }
  EXPECT_EQ(checked, 5);
  EXPECT_GT(previous, 1.0);  // a metre along the link spans the fringes: dB-sized
  link.position_covariance = 1e4 * Eigen::Matrix2d::Identity();
  EXPECT_LE(evaluate_image(hand.law, -70.0, hand.d, link).fringe_variance, 5.57 * 5.57 + 1e-12);
}

TEST(TightImage, StateCovarianceReachesTheLawInRoadAxes) {
  // GIVEN a reading on a road along +x and a state covariance of 0.3² m² east, 0.1² m² north
  // (no yaw variance) WHEN predicted THEN the value is the averaged law's over that
  // covariance in road axes (along the separation, lateral), and the Jacobian is the law's
  // slopes through the geometry.
  const ImageLaw law = tunnel_law();
  ImageReading reading;
  reading.reading.p_tag_enu = Eigen::Vector3d(9.0, -3.5, 0.0);
  reading.reading.p_antenna_body = Eigen::Vector3d(0.0, 0.0, 0.5);
  reading.reading.r1 = -71.0;
  reading.tag_offset_m = -3.5;
  reading.frame.normal = Eigen::Vector2d(0.0, 1.0);
  reading.state_covariance.diagonal() << 0.09, 0.01, 0.0;
  State x = State::Zero();
  x(kPe) = 4.0;
  x(kPn) = -1.0;
  const ScalarPrediction p = predict_rssi_image(x, reading, law);
  const double d = std::sqrt(25.0 + 2.5 * 2.5 + 0.25);
  ImageLink link{-3.5, 0.0, -1.0, 0.5};
  link.position_covariance.diagonal() << 0.09, 0.01;
  const ImageValue v = evaluate_image(law, -71.0, d, link);
  EXPECT_NEAR(p.value, v.h, 1e-9);
  EXPECT_EQ(p.variance, 0.0);  // the fringes' variance only when asked for
  reading.fringe_variance = true;
  link.fringe_variance = true;
  const double fringe = evaluate_image(law, -71.0, d, link).fringe_variance;
  EXPECT_GT(fringe, 0.0);
  EXPECT_NEAR(predict_rssi_image(x, reading, law).variance, fringe, 1e-12);
  // Antenna − tag = (−5, 2.5): ∂d/∂pe = −5/d, ∂d/∂pn = 2.5/d, and ∂offset/∂pn = 1.
  EXPECT_NEAR(p.H(kPe), v.dh_dd * (-5.0 / d), 1e-9);
  EXPECT_NEAR(p.H(kPn), v.dh_dd * (2.5 / d) + v.dh_doffset, 1e-9);
  // The along and lateral variances are not interchangeable: swapped, the value moves.
  link.position_covariance.diagonal() << 0.01, 0.09;
  EXPECT_GT(std::abs(evaluate_image(law, -71.0, d, link).h - p.value), 1e-6);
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

// pair_with_track by hand: a straight east-west road, a car at 10 m/s, one antenna 1 m ahead,
// 0.5 m left and 0.8 m up; the interpolated pose, the lever arm rotated by ψ and the road
// coordinates of both ends, plus each reason a reading is left out.
TEST(TightCalibration, PairWithTrackByHand) {
  site::Tag near;
  near.id = 7;
  near.position_enu = Eigen::Vector3d(5.0, 2.0, 0.0);
  site::Tag far = near;
  far.id = 8;
  far.position_enu = Eigen::Vector3d(500.0, 0.0, 0.0);
  far.r1 = -64.0;
  const site::TagDatabase tags({near, far});
  const std::vector<Eigen::Vector3d> antennas = {Eigen::Vector3d(1.0, 0.5, 0.8)};
  geo::RoadSpec spec;
  spec.centreline = {Eigen::Vector3d(-100.0, 0.0, 0.0), Eigen::Vector3d(1000.0, 0.0, 0.0)};
  spec.lane_widths_m = {3.5, 3.5};
  const geo::Road road(spec);
  const std::vector<TrackPose> track = {{0.0, Eigen::Vector3d(0.0, 0.0, 0.0), 0.0},
                                        {1.0, Eigen::Vector3d(10.0, 0.0, 0.0), 0.0}};
  const std::vector<io::RfidRecord> readings = {
      {0.4, 0, 7, -75.0},   // car at 4 m: antenna (5, 0.5, 0.8)
      {1.5, 0, 7, -75.0},   // after the track
      {0.5, 0, 99, -75.0},  // unknown tag
      {0.5, 3, 7, -75.0},   // unknown antenna
      {0.6, 0, 8, -75.0},   // 494 m away
  };
  PairingSite site;
  site.tags = &tags;
  site.antennas = &antennas;
  site.road = &road;
  PairingCounts counts;
  const std::vector<CalibrationPair> pairs = pair_with_track(readings, track, site, &counts);
  ASSERT_EQ(pairs.size(), 1U);
  EXPECT_NEAR(pairs[0].distance_m, std::hypot(1.5, 0.8), 1e-12);
  EXPECT_EQ(pairs[0].rssi, -75.0);
  EXPECT_EQ(pairs[0].r1_offset, 0.0);
  EXPECT_NEAR(pairs[0].link.tag_offset_m, 2.0, 1e-12);
  EXPECT_NEAR(pairs[0].link.antenna_offset_m, 0.5, 1e-12);
  EXPECT_NEAR(pairs[0].link.antenna_height_m, 0.8, 1e-12);
  EXPECT_EQ(counts.readings, 5U);
  EXPECT_EQ(counts.paired, 1U);
  EXPECT_EQ(counts.outside_track, 1U);
  EXPECT_EQ(counts.unknown_tag, 1U);
  EXPECT_EQ(counts.unknown_antenna, 1U);
  EXPECT_EQ(counts.beyond_range, 1U);

  // Heading north: the lever arm (1, 0.5) turns into (−0.5, 1); a tag r1 is an offset.
  const std::vector<TrackPose> north = {
      {0.0, Eigen::Vector3d(0.0, 0.0, 0.0), std::numbers::pi / 2},
      {1.0, Eigen::Vector3d(0.0, 10.0, 0.0), std::numbers::pi / 2}};
  site.road = nullptr;
  site.max_range_m = 1000.0;
  site.law_r1 = -70.0;
  const std::vector<CalibrationPair> turned =
      pair_with_track({{0.2, 0, 8, -90.0}}, north, site, nullptr);
  ASSERT_EQ(turned.size(), 1U);
  EXPECT_NEAR(turned[0].distance_m,
              (Eigen::Vector3d(500.0, 0.0, 0.0) - Eigen::Vector3d(-0.5, 3.0, 0.8)).norm(), 1e-9);
  EXPECT_NEAR(turned[0].r1_offset, 6.0, 1e-12);
}

// A log-distance channel of exponent 2 with the tunnel's link geometry: the image law with
// every coefficient 0 is that law, so it cannot be 10 % better, and auto keeps log-distance.
std::vector<CalibrationPair> log_distance_pairs(double sigma_db, unsigned seed) {
  ImageLaw law = tunnel_law();
  law.wall_reflection = law.floor_reflection = law.ceiling_reflection = 0.0;
  return synthetic_pairs(law, sigma_db, seed);
}

TEST(TightCalibration, AutoChoosesTheImageLawOnlyWhereTheSurveyCallsForIt) {
  SurveyLawOptions options;
  options.image = tunnel_law();
  options.image->r1 = -60.0;  // a starting value only: r1 and the coefficients are fitted
  const std::vector<CalibrationPair> image_pairs = synthetic_pairs(tunnel_law(), 3.0, 11);
  const SurveyLaw image = fit_survey_law(image_pairs, options);
  ASSERT_TRUE(image.image.has_value());
  EXPECT_TRUE(image.image_chosen) << image.reason;
  // 3 dB of Gaussian noise: the fit's residual σ comes back to it (±10 % for the sample).
  EXPECT_NEAR(image.image_residuals.std, 3.0, 0.3);
  EXPECT_NEAR(image.image_residuals.mad_sigma, 3.0, 0.3);
  EXPECT_GT(image.distance_residuals.rms, image.image_residuals.rms / 0.9);

  const SurveyLaw plain = fit_survey_law(log_distance_pairs(3.0, 12), options);
  EXPECT_FALSE(plain.image_chosen) << plain.reason;
  EXPECT_NEAR(plain.distance.exponent, 2.0, 0.05);
  EXPECT_NEAR(plain.distance.r1, -70.0, 0.3);

  options.kind = SurveyLawKind::kImage;
  EXPECT_TRUE(fit_survey_law(log_distance_pairs(3.0, 12), options).image_chosen);
  options.image.reset();
  EXPECT_THROW(static_cast<void>(fit_survey_law(image_pairs, options)), Error);
  options.kind = SurveyLawKind::kAuto;
  const std::vector<CalibrationPair> few(image_pairs.begin(),
                                         image_pairs.begin() + kMinCalibrationPairs - 1);
  EXPECT_THROW(static_cast<void>(fit_survey_law(few, options)), Error);
}

// What survey_law_config writes is a tight config that reads back to the fitted law.
TEST(TightCalibration, SurveyLawConfigReadsBackAsTightOptions) {
  SurveyLawOptions options;
  options.image = tunnel_law();
  const SurveyLaw image = fit_survey_law(synthetic_pairs(tunnel_law(), 3.0, 13), options);
  ASSERT_TRUE(image.image_chosen);
  const TightOptions read = TightOptions::from_yaml(survey_law_config(image));
  ASSERT_TRUE(read.image.frequency_mhz.has_value());
  EXPECT_DOUBLE_EQ(*read.image.frequency_mhz, 312.0);
  EXPECT_DOUBLE_EQ(read.image.wall_reflection, image.image->wall_reflection);
  EXPECT_DOUBLE_EQ(read.image.floor_reflection, image.image->floor_reflection);
  EXPECT_DOUBLE_EQ(read.image.ceiling_reflection, image.image->ceiling_reflection);
  ASSERT_TRUE(read.ranging.r1.has_value());
  EXPECT_DOUBLE_EQ(*read.ranging.r1, image.image->r1);
  EXPECT_DOUBLE_EQ(read.rssi_sigma, image.image_residuals.mad_sigma);

  const SurveyLaw plain = fit_survey_law(log_distance_pairs(2.0, 14), options);
  ASSERT_FALSE(plain.image_chosen);
  const TightOptions distance = TightOptions::from_yaml(survey_law_config(plain));
  EXPECT_FALSE(distance.image.frequency_mhz.has_value());
  ASSERT_TRUE(distance.ranging.exponent.has_value());
  EXPECT_DOUBLE_EQ(*distance.ranging.exponent, plain.distance.exponent);
  EXPECT_DOUBLE_EQ(*distance.ranging.r1, plain.distance.r1);

  // A noise-free survey: residuals ~1e-15, but the filter is never told σ below 1 dB.
  const SurveyLaw exact = fit_survey_law(log_distance_pairs(1e-12, 15), options);
  EXPECT_LT(exact.distance_residuals.rms, 1e-9);
  EXPECT_DOUBLE_EQ(TightOptions::from_yaml(survey_law_config(exact)).rssi_sigma, 1.0);
}

}  // namespace
}  // namespace tagnav::estimators::tight
