// RF channel: path-loss laws (T Table V), the image model's departure from log-linearity
// (the basis of S Table 1), shadowing statistics (Gudmundson), fading power, ALOHA.
#include "tagnav/sim/channel.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "tagnav/core/error.hpp"

#include "tagnav/sim/profiles.hpp"
#include "tagnav/sim/random.hpp"

namespace tagnav::sim {
namespace {

// Least-squares fit r = a + b log10(d); returns the RMS residual [dB].
double log_linear_residual_rms(const std::vector<double>& d, const std::vector<double>& r) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = static_cast<double>(d.size());
  for (std::size_t i = 0; i < d.size(); ++i) {
    const double x = std::log10(d[i]);
    sx += x;
    sy += r[i];
    sxx += x * x;
    sxy += x * r[i];
  }
  const double b = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  const double a = (sy - b * sx) / n;
  double ss = 0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    const double e = r[i] - a - b * std::log10(d[i]);
    ss += e * e;
  }
  return std::sqrt(ss / n);
}

TEST(Channel, LogDistanceReproducesTogashiTableV) {
  const ChannelOptions c = channel_profile(Profile::kTogashi);
  const LinkEnd nowhere;
  // T Table V: -70 dBm <-> 1 m, -90 <-> 10 m, -100 <-> 31.6 m, -110 <-> 100 m (n = 2).
  EXPECT_NEAR(mean_received_power_dbm(c, -70.0, 1.0, nowhere, nowhere), -70.0, 1e-12);
  EXPECT_NEAR(mean_received_power_dbm(c, -70.0, 10.0, nowhere, nowhere), -90.0, 1e-12);
  EXPECT_NEAR(mean_received_power_dbm(c, -70.0, 31.6, nowhere, nowhere), -100.0, 0.01);
  EXPECT_NEAR(mean_received_power_dbm(c, -70.0, 100.0, nowhere, nowhere), -110.0, 1e-12);
  // The 40 m range and the sensitivity agree.
  EXPECT_NEAR(mean_received_power_dbm(c, -70.0, 40.0, nowhere, nowhere), c.sensitivity_dbm, 1e-9);
}

TEST(Channel, ImageModelWithoutReflectionsIsFreeSpace) {
  ChannelOptions c;
  c.propagation = PropagationModel::kImage;
  c.image.width_m = 6.0;
  c.image.height_m = 5.0;
  c.image.wall_reflection = c.image.floor_reflection = c.image.ceiling_reflection = 0.0;
  for (double d : {0.5, 2.0, 7.5}) {
    const LinkEnd tag{d, 1.0, 1.0}, antenna{0.0, 1.0, 1.0};
    EXPECT_NEAR(mean_received_power_dbm(c, -60.0, d, tag, antenna), -60.0 - 20.0 * std::log10(d),
                1e-9);
  }
}

TEST(Channel, TunnelIsNotLogLinearInDistance) {
  // GIVEN the S tunnel calibration channel and a free-space one, sampled on S's distances
  ChannelOptions tunnel = calibration_channel(CalibrationSite::kTunnel);
  ChannelOptions outdoor = calibration_channel(CalibrationSite::kOutdoor);
  ChannelOptions free_space = tunnel;
  free_space.propagation = PropagationModel::kLogDistance;
  std::vector<double> d, r_tunnel, r_outdoor, r_free;
  for (double x = 0.5; x <= 9.0; x += 0.05) {
    const LinkEnd tag{x, 0.0, 1.0}, reader{0.0, 0.0, 1.0};
    d.push_back(x);
    r_tunnel.push_back(mean_received_power_dbm(tunnel, -50.0, x, tag, reader));
    r_outdoor.push_back(mean_received_power_dbm(outdoor, -50.0, x, tag, reader));
    r_free.push_back(mean_received_power_dbm(free_space, -50.0, x, tag, reader));
  }
  // THEN a log-distance fit is exact in free space, and off by about 2 dB in the tunnel
  // (multipath ripple), more than outdoors (two-ray ground only): S Table 1's ordering.
  EXPECT_LT(log_linear_residual_rms(d, r_free), 1e-9);
  const double tunnel_rms = log_linear_residual_rms(d, r_tunnel);
  const double outdoor_rms = log_linear_residual_rms(d, r_outdoor);
  EXPECT_GT(tunnel_rms, 1.0);
  EXPECT_GT(tunnel_rms, outdoor_rms);
}

TEST(Channel, ShadowingHasConfiguredSigmaAndGudmundsonCorrelation) {
  // GIVEN many independent links sampled every 0.5 m of travel
  constexpr double kSigma = 4.0, kDc = 5.0, kStep = 0.5;
  constexpr int kLinks = 400, kSamples = 400;
  ShadowingField field(kSigma, kDc, RandomStream(11, Stream::kChannel));
  std::vector<std::vector<double>> x(kLinks, std::vector<double>(kSamples));
  for (int k = 0; k < kSamples; ++k) {
    for (int link = 0; link < kLinks; ++link)
      x[link][k] = field.sample(static_cast<std::uint64_t>(link), k * kStep);
  }
  // THEN the sample sigma is 4 dB and the autocorrelation at the decorrelation distance is
  // e^-1. Effective sample size: N (1 - rho)/(1 + rho) with rho = e^-0.1 -> 160000 * 0.05 = 8000;
  // sigma's relative standard error 1/sqrt(2 * 8000) = 0.8 % -> tolerance 3 % (~4 standard errors).
  double s2 = 0.0, c_lag = 0.0;
  std::size_t n = 0, n_lag = 0;
  const int lag = static_cast<int>(kDc / kStep);
  for (int link = 0; link < kLinks; ++link) {
    for (int k = 0; k < kSamples; ++k) {
      s2 += x[link][k] * x[link][k];
      ++n;
      if (k + lag < kSamples) {
        c_lag += x[link][k] * x[link][k + lag];
        ++n_lag;
      }
    }
  }
  const double sigma = std::sqrt(s2 / static_cast<double>(n));
  const double rho = c_lag / static_cast<double>(n_lag) / (sigma * sigma);
  EXPECT_NEAR(sigma, kSigma, 0.03 * kSigma);
  // Standard error of rho at lag d_c over ~8000 effective pairs ~ 0.01: tolerance 0.04.
  EXPECT_NEAR(rho, std::exp(-1.0), 0.04);
  EXPECT_EQ(field.active_links(), static_cast<std::size_t>(kLinks));
  field.prune(kSamples * kStep + 1000.0, 100.0);
  EXPECT_EQ(field.active_links(), 0U);
}

TEST(Channel, FadingHasUnitMeanPower) {
  const RandomStream random(5, Stream::kChannel);
  for (const FadingModel model : {FadingModel::kRayleigh, FadingModel::kRician}) {
    ChannelOptions c;
    c.fading = model;
    c.rician_k_db = 6.0;
    double sum = 0.0, sum2 = 0.0;
    constexpr int kN = 200000;
    for (int i = 0; i < kN; ++i) {
      const double g =
          std::pow(10.0, fading_gain_db(c, random.normal(i), random.normal2(i)) / 10.0);
      sum += g;
      sum2 += g * g;
    }
    const double mean = sum / kN;
    // Rayleigh power is exponential (variance 1): standard error 1/sqrt(N) = 0.0022.
    EXPECT_NEAR(mean, 1.0, 0.01);
    const double variance = sum2 / kN - mean * mean;
    // Power variance (2K + 1) / (K + 1)^2: 1 for Rayleigh, 0.55 for K = 6 dB (3.98).
    const double k = model == FadingModel::kRayleigh ? 0.0 : std::pow(10.0, 0.6);
    EXPECT_NEAR(variance, (2 * k + 1) / ((k + 1) * (k + 1)), 0.05);
  }
}

TEST(Channel, PureAlohaSuccessIsExpMinusTwoG) {
  // GIVEN Poisson packet arrivals at offered load G (packets per air time)
  constexpr double kAirTime = 0.01;
  constexpr int kPackets = 100000;
  const RandomStream random(21, Stream::kWorld);
  for (const double g : {0.1, 0.25, 0.5, 1.0}) {
    std::vector<AirPacket> packets;
    double t = 0.0;
    for (int i = 0; i < kPackets; ++i) {
      t += -std::log(random.uniform(static_cast<std::uint64_t>(g * 1000), i)) * kAirTime / g;
      packets.push_back({t, -60.0});
    }
    const auto received =
        resolve_collisions(packets, kAirTime, std::numeric_limits<double>::infinity());
    std::size_t ok = 0;
    for (bool r : received) ok += r ? 1 : 0;
    const double rate = static_cast<double>(ok) / kPackets;
    const double expected = std::exp(-2.0 * g);
    // Binomial standard error sqrt(p (1 - p) / N) <= 0.0016: 4 standard errors.
    const double tolerance = 4.0 * std::sqrt(expected * (1.0 - expected) / kPackets);
    EXPECT_NEAR(rate, expected, tolerance) << "G = " << g;
  }
}

TEST(Channel, CaptureLetsTheStrongerPacketThrough) {
  const std::vector<AirPacket> packets{{0.000, -60.0}, {0.004, -75.0}, {0.100, -80.0}};
  const auto pure = resolve_collisions(packets, 0.01, std::numeric_limits<double>::infinity());
  EXPECT_FALSE(pure[0]);
  EXPECT_FALSE(pure[1]);
  EXPECT_TRUE(pure[2]);
  const auto capture = resolve_collisions(packets, 0.01, 6.0);
  EXPECT_TRUE(capture[0]);  // 15 dB stronger than its interferer
  EXPECT_FALSE(capture[1]);
  EXPECT_TRUE(capture[2]);
}

TEST(Channel, OutputUnitQuantisesAndMaps) {
  ChannelOptions c;
  c.quantisation_step = 1.0;
  EXPECT_DOUBLE_EQ(to_output_unit(c, -71.4), -71.0);
  EXPECT_DOUBLE_EQ(to_output_unit(c, -200.0), -130.0);  // clamped to the dBm range
  c.unit = io::RssiUnit::kNormalised255;
  c.normalised_dbm_at_0 = -90.0;
  c.normalised_dbm_at_255 = -30.0;
  EXPECT_DOUBLE_EQ(to_output_unit(c, -60.0), 128.0);  // 127.5 rounds half away from zero
  EXPECT_DOUBLE_EQ(to_output_unit(c, -10.0), 255.0);
  EXPECT_DOUBLE_EQ(to_output_unit(c, -95.0), 0.0);
}

TEST(Channel, ValidateNamesTheField) {
  ChannelOptions c;
  c.shadowing_decorrelation_m = -1.0;
  try {
    c.validate();
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.where().field, "shadowing_decorrelation_m");
  }
}

TEST(Random, StreamsAreIndependentAndOrderFree) {
  const RandomStream a(1, Stream::kImu), b(1, Stream::kWheel), a2(2, Stream::kImu);
  EXPECT_NE(a.bits(5), b.bits(5));
  EXPECT_NE(a.bits(5), a2.bits(5));
  EXPECT_EQ(a.bits(5, 6, 7), RandomStream(1, Stream::kImu).bits(5, 6, 7));
  double mean = 0.0;
  for (int i = 0; i < 100000; ++i) mean += a.uniform(i);
  EXPECT_NEAR(mean / 100000, 0.5, 0.004);  // standard error 0.0009
}

}  // namespace
}  // namespace tagnav::sim
