#include "tagnav/sim/channel.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

#include "tagnav/core/error.hpp"

namespace tagnav::sim {
namespace {

constexpr double kSpeedOfLight = 299792458.0;  // [m/s]
constexpr double kMinDistanceM = 0.1;          // near-field clamp: the far-field laws need d >> 0
constexpr double kDbmFloor = -130.0;           // dBm output range (io default validation range)
constexpr double kDbmCeiling = 0.0;

[[noreturn]] void bad(const std::string& field, const std::string& message) {
  throw Error("", 0, field, message);
}

void require(bool ok, const char* field, const char* message) {
  if (!ok) bad(field, message);
}

}  // namespace

void ChannelOptions::validate() const {
  require(std::isfinite(r1_dbm) && r1_dbm < 0.0 && r1_dbm > -200.0, "r1_dbm",
          "expected a finite power in (-200, 0) dBm");
  require(r1_spread_db >= 0.0 && r1_spread_db < 30.0, "r1_spread_db",
          "expected 0 <= spread < 30 dB");
  require(path_loss_exponent > 0.0 && path_loss_exponent <= 10.0, "path_loss_exponent",
          "expected 0 < n <= 10");
  require(shadowing_sigma_db >= 0.0 && shadowing_sigma_db < 30.0, "shadowing_sigma_db",
          "expected 0 <= sigma < 30 dB");
  require(shadowing_decorrelation_m > 0.0 && std::isfinite(shadowing_decorrelation_m),
          "shadowing_decorrelation_m", "expected a positive distance in metres");
  require(std::isfinite(rician_k_db) && std::abs(rician_k_db) <= 40.0, "rician_k_db",
          "expected a K factor in [-40, 40] dB");
  require(std::abs(image.wall_reflection) <= 1.0, "image.wall_reflection",
          "expected a coefficient in [-1, 1]");
  require(std::abs(image.floor_reflection) <= 1.0, "image.floor_reflection",
          "expected a coefficient in [-1, 1]");
  require(std::abs(image.ceiling_reflection) <= 1.0, "image.ceiling_reflection",
          "expected a coefficient in [-1, 1]");
  require(image.max_order >= 0 && image.max_order <= 10, "image.max_order",
          "expected 0 <= order <= 10");
  require(image.width_m >= 0.0, "image.width_m", "expected a width >= 0 m");
  require(image.height_m >= 0.0, "image.height_m", "expected a height >= 0 m");
  require(image.frequency_hz > 1e6 && image.frequency_hz < 1e11, "image.frequency_hz",
          "expected a carrier between 1 MHz and 100 GHz");
  require(std::isfinite(sensitivity_dbm) && sensitivity_dbm < 0.0, "sensitivity_dbm",
          "expected a finite power below 0 dBm");
  require(max_range_m > 0.0 && std::isfinite(max_range_m), "max_range_m",
          "expected a positive range in metres");
  require(normalised_dbm_at_255 > normalised_dbm_at_0, "normalised_dbm_at_255",
          "expected normalised_dbm_at_255 > normalised_dbm_at_0");
  require(quantisation_step >= 0.0 && std::isfinite(quantisation_step), "quantisation_step",
          "expected a step >= 0");
  require(tx_interval_s > 0.0 && std::isfinite(tx_interval_s), "tx_interval_s",
          "expected a positive interval");
  require(tx_jitter_s >= 0.0 && tx_jitter_s < 0.5 * tx_interval_s, "tx_jitter_s",
          "expected 0 <= jitter < tx_interval_s / 2");
  require(air_time_s >= 0.0 && air_time_s < tx_interval_s, "air_time_s",
          "expected 0 <= air time < tx_interval_s");
  require(capture_threshold_db >= 0.0, "capture_threshold_db",
          "expected a threshold >= 0 dB (inf = pure ALOHA)");
  require(dead_tag_fraction >= 0.0 && dead_tag_fraction <= 1.0, "dead_tag_fraction",
          "expected a fraction in [0, 1]");
  require(outlier_probability >= 0.0 && outlier_probability <= 1.0, "outlier_probability",
          "expected a probability in [0, 1]");
  require(outlier_sigma_db >= 0.0 && outlier_sigma_db < 100.0, "outlier_sigma_db",
          "expected 0 <= sigma < 100 dB");
  require(std::isfinite(outlier_offset_db) && std::abs(outlier_offset_db) <= 100.0,
          "outlier_offset_db", "expected an offset in [-100, 100] dB");
  require(outage_rate_per_min >= 0.0 && std::isfinite(outage_rate_per_min), "outage_rate_per_min",
          "expected a rate >= 0 per minute");
  require(outage_mean_duration_s > 0.0, "outage_mean_duration_s", "expected a positive duration");
  for (const auto& outage : outages) {
    require(outage.duration_s > 0.0 && outage.start_s >= 0.0, "outages",
            "expected start_s >= 0 and duration_s > 0");
  }
}

double mean_received_power_dbm(const ChannelOptions& options, double r1_dbm, double distance_m,
                               const LinkEnd& tag, const LinkEnd& antenna) {
  const double d = std::max(distance_m, kMinDistanceM);
  if (options.propagation == PropagationModel::kLogDistance) {
    return r1_dbm - 10.0 * options.path_loss_exponent * std::log10(d);  // T eq. (1), n general
  }
  // Image model: the field is the coherent sum of the direct ray and its images in the walls
  // (y), floor and ceiling (z), each a free-space ray e^{-jkd}/d times the product of the
  // reflection coefficients met. Normalised so that the direct ray alone gives
  // r1 - 20 log10 d.
  const auto& im = options.image;
  const double k = 2.0 * std::numbers::pi * im.frequency_hz / kSpeedOfLight;
  const double dy0 = antenna.offset_m - tag.offset_m;
  const double dz0 = antenna.height_m - tag.height_m;
  // Along-track separation chosen so that the direct ray has the true 3-D length (the tunnel
  // is unrolled along its axis; exact when straight).
  const double ds2 = std::max(0.0, d * d - dy0 * dy0 - dz0 * dz0);
  const bool walls = im.width_m > 0.0 && im.wall_reflection != 0.0;
  const bool ceiling = im.height_m > 0.0 && im.ceiling_reflection != 0.0;
  const bool floor = im.floor_reflection != 0.0;
  const int order = im.max_order;

  // Lateral images: y' = y + W/2 in [0, W]; images 2mW + y' (2|m| reflections) and
  // 2mW - y' (|2m - 1| reflections).
  struct Image1d {
    double coordinate;
    double gain;
  };
  std::vector<Image1d> ys, zs;
  ys.reserve(2 * static_cast<std::size_t>(order) + 1);
  zs.reserve(2 * static_cast<std::size_t>(order) + 1);
  if (walls) {
    const double w = im.width_m;
    const double yt = tag.offset_m + 0.5 * w;
    for (int m = -order; m <= order; ++m) {
      const int n_even = 2 * std::abs(m);
      if (n_even <= order)
        ys.push_back({2.0 * m * w + yt - 0.5 * w, std::pow(im.wall_reflection, n_even)});
      const int n_odd = std::abs(2 * m - 1);
      if (n_odd <= order)
        ys.push_back({2.0 * m * w - yt - 0.5 * w, std::pow(im.wall_reflection, n_odd)});
    }
  } else {
    ys.push_back({tag.offset_m, 1.0});
  }
  if (ceiling) {
    const double h = im.height_m;
    const double zt = tag.height_m;
    for (int m = -order; m <= order; ++m) {
      // 2mH + z: |m| floor and |m| ceiling reflections.
      if (2 * std::abs(m) <= order) {
        zs.push_back({2.0 * m * h + zt, std::pow(im.floor_reflection, std::abs(m)) *
                                            std::pow(im.ceiling_reflection, std::abs(m))});
      }
      // 2mH - z: m >= 1: m ceiling + (m - 1) floor; m <= 0: (|m| + 1) floor + |m| ceiling.
      const int n_floor = m >= 1 ? m - 1 : -m + 1;
      const int n_ceiling = m >= 1 ? m : -m;
      if (n_floor + n_ceiling <= order) {
        zs.push_back({2.0 * m * h - zt, std::pow(im.floor_reflection, n_floor) *
                                            std::pow(im.ceiling_reflection, n_ceiling)});
      }
    }
  } else {
    zs.push_back({tag.height_m, 1.0});
    if (floor && order >= 1) zs.push_back({-tag.height_m, im.floor_reflection});  // two-ray ground
  }

  std::complex<double> field(0.0, 0.0);
  for (const auto& y : ys) {
    const double dy = antenna.offset_m - y.coordinate;
    for (const auto& z : zs) {
      const double dz = antenna.height_m - z.coordinate;
      const double path = std::max(std::sqrt(ds2 + dy * dy + dz * dz), kMinDistanceM);
      const double amplitude = y.gain * z.gain / path;
      field += amplitude * std::complex<double>(std::cos(k * path), -std::sin(k * path));
    }
  }
  const double magnitude = std::max(std::abs(field), 1e-12);
  return r1_dbm + 20.0 * std::log10(magnitude);
}

double fading_gain_db(const ChannelOptions& options, double x, double y) {
  if (options.fading == FadingModel::kNone) return 0.0;
  const double k_factor =
      options.fading == FadingModel::kRayleigh ? 0.0 : std::pow(10.0, options.rician_k_db / 10.0);
  const double los = std::sqrt(k_factor / (k_factor + 1.0));
  const double scatter = std::sqrt(1.0 / (2.0 * (k_factor + 1.0)));
  const double re = los + scatter * x;
  const double im = scatter * y;
  return 10.0 * std::log10(std::max(re * re + im * im, 1e-12));
}

void output_unit_range(const ChannelOptions& options, double* min_value, double* max_value) {
  if (options.unit == io::RssiUnit::kNormalised255) {
    *min_value = 0.0;
    *max_value = 255.0;
  } else {
    *min_value = kDbmFloor;
    *max_value = kDbmCeiling;
  }
}

double to_output_unit(const ChannelOptions& options, double power_dbm) {
  double value = power_dbm;
  if (options.unit == io::RssiUnit::kNormalised255) {
    value = 255.0 * (power_dbm - options.normalised_dbm_at_0) /
            (options.normalised_dbm_at_255 - options.normalised_dbm_at_0);
  }
  if (options.quantisation_step > 0.0) {
    value = options.quantisation_step * std::round(value / options.quantisation_step);
  }
  double lo, hi;
  output_unit_range(options, &lo, &hi);
  return std::clamp(value, lo, hi);
}

ShadowingField::ShadowingField(double sigma_db, double decorrelation_m, RandomStream stream)
    : sigma_db_(sigma_db), decorrelation_m_(decorrelation_m), stream_(stream) {}

double ShadowingField::sample(std::uint64_t link, double travelled_m) {
  if (sigma_db_ == 0.0) return 0.0;
  auto [it, inserted] = links_.try_emplace(link);
  State& state = it->second;
  const double innovation = stream_.normal(link, state.count, 0x5AD0);
  if (inserted) {
    state.value = sigma_db_ * innovation;
  } else {
    // Gudmundson: R(dx) = sigma^2 exp(-|dx| / d_c); the AR(1) recursion realises it exactly
    // for irregular spacing.
    const double rho = std::exp(-std::abs(travelled_m - state.travelled_m) / decorrelation_m_);
    state.value =
        rho * state.value + std::sqrt(std::max(0.0, 1.0 - rho * rho)) * sigma_db_ * innovation;
  }
  state.travelled_m = travelled_m;
  ++state.count;
  return state.value;
}

void ShadowingField::prune(double travelled_m, double forget_after_m) {
  std::erase_if(links_, [&](const auto& entry) {
    return travelled_m - entry.second.travelled_m > forget_after_m;
  });
}

std::vector<bool> resolve_collisions(const std::vector<AirPacket>& packets, double air_time_s,
                                     double capture_threshold_db) {
  std::vector<bool> received(packets.size(), true);
  if (air_time_s <= 0.0) return received;
  for (std::size_t i = 0; i < packets.size(); ++i) {
    auto survives_against = [&](std::size_t j) {
      return packets[i].power_dbm - packets[j].power_dbm >= capture_threshold_db;
    };
    for (std::size_t j = i; j-- > 0 && packets[i].start_s - packets[j].start_s < air_time_s;) {
      if (!survives_against(j)) {
        received[i] = false;
        break;
      }
    }
    if (!received[i]) continue;
    for (std::size_t j = i + 1;
         j < packets.size() && packets[j].start_s - packets[i].start_s < air_time_s; ++j) {
      if (!survives_against(j)) {
        received[i] = false;
        break;
      }
    }
  }
  return received;
}

}  // namespace tagnav::sim
