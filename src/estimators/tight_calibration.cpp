#include "tagnav/estimators/tight_calibration.hpp"

#include <yaml-cpp/yaml.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

#include "tagnav/core/error.hpp"
#include "tagnav/math/angles.hpp"

namespace tagnav::estimators::tight {
namespace {

constexpr double kTrimSigmas = 3.0;
// Coefficients stay inside (−1, 1): |Γ| = 1 is a lossless surface, whose image series does
// not converge with the order.
constexpr double kMaxReflection = 0.95;
// Grid of the coarse search per coefficient (the sign of a grazing reflection off concrete or
// asphalt is negative; 0 = the surface absent).
constexpr std::array<double, 5> kGrid = {-0.8, -0.6, -0.4, -0.2, 0.0};
// Residuals are clipped here in the grid's score, so that a few deep fades do not pick the
// coefficients [dataset unit × units_per_db].
constexpr double kClipDb = 15.0;
constexpr double kHuberK = 1.5;
constexpr int kMaxIterations = 25;
constexpr double kDerivativeStep = 1e-4;  // on a coefficient of order 0.1–1
constexpr std::size_t kGridPairs = 600;

struct Residuals {
  std::vector<double> e;
  double mean = 0.0;
};

double median_abs(std::vector<double> values) {
  for (double& v : values) v = std::abs(v);
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

double median(std::vector<double> values) {
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

LawResiduals residual_summary(const std::vector<double>& e) {
  LawResiduals out;
  out.count = e.size();
  if (e.empty()) return out;
  double sum = 0.0, sum2 = 0.0;
  for (const double v : e) {
    sum += v;
    sum2 += v * v;
    out.max_abs = std::max(out.max_abs, std::abs(v));
  }
  const double n = static_cast<double>(e.size());
  out.mean = sum / n;
  out.rms = std::sqrt(sum2 / n);
  out.std = std::sqrt(std::max(0.0, sum2 / n - out.mean * out.mean));
  const double m = median(e);
  std::vector<double> deviation(e.size());
  for (std::size_t i = 0; i < e.size(); ++i) deviation[i] = std::abs(e[i] - m);
  out.mad_sigma = 1.4826 * median(std::move(deviation));  // σ of a normal from its MAD
  return out;
}

// The filter's RSSI σ from a fit's residuals: the robust σ (the Huber rows take the tails),
// the RMS when quantisation leaves a MAD of 0, and never below kMinRssiSigmaDb: a perfect
// (noise-free) survey leaves residuals of 1e-15 dB, and a filter told σ ≈ 0 trusts every
// reading beyond its own model error (the image law's linear road frame, the start seeds)
// and diverges (`default_noise_free` seeds 1-3: 21 m RMS; `togashi_main_0p5_noise_free`
// 25 m). 1 dB is the resolution of T's reader (Table V steps); chosen on the tuning seeds
// 101-105 of both noise-free presets among 0.5 / 1 / 2 dB (default_noise_free 0.38 / 0.17 /
// 0.29 m, togashi 0.01 / 0.01 / 0.02 m). Every survey with noise has σ > 2 dB, unchanged.
constexpr double kMinRssiSigmaDb = 1.0;
double positive_sigma(const LawResiduals& r, double units_per_db) {
  return std::max(r.mad_sigma > 0.0 ? r.mad_sigma : r.rms, kMinRssiSigmaDb * units_per_db);
}

// The options docs/methods/tight.md recommends with the image law (its "Recommended config
// for an image-law tunnel", chosen on the tuning seeds 101–105 of `default`): a start grid
// fine enough to put a hypothesis inside the right λ/2 fringe, the lock monitor, and the IMU
// input held through short IMU gaps.
constexpr double kImageStartStationStepM = 0.5;
constexpr double kImageStartLateralStepM = 0.875;
constexpr int kImageStartMaxHypotheses = 20000;
constexpr double kImageImuTimeoutS = 5.0;
constexpr int kImageLockMaxGated = 3;

}  // namespace

CalibrationFit fit_log_distance(const std::vector<CalibrationPair>& pairs, RssiLaw& law) {
  CalibrationFit fit;
  double r1 = 0.0;
  double n = 0.0;
  double sigma = std::numeric_limits<double>::infinity();
  for (int round = 0; round < 2; ++round) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0, count = 0;
    for (const CalibrationPair& q : pairs) {
      const double x = -10.0 * std::log10(q.distance_m);
      const double y = q.rssi - q.r1_offset;
      if (round > 0 && std::abs(y - (r1 + n * x)) > kTrimSigmas * sigma) continue;
      sx += x;
      sy += y;
      sxx += x * x;
      sxy += x * y;
      ++count;
    }
    const double det = count * sxx - sx * sx;
    if (count < static_cast<double>(kMinCalibrationPairs) || !(det > 0.0)) return fit;
    n = (count * sxy - sx * sy) / det;  // y = r1 + n x with x = −10 log10 d
    r1 = (sy - n * sx) / count;
    double ss = 0.0;
    for (const CalibrationPair& q : pairs) {
      const double e = q.rssi - q.r1_offset - (r1 + n * (-10.0 * std::log10(q.distance_m)));
      ss += e * e;
    }
    sigma = std::sqrt(ss / static_cast<double>(pairs.size()));
    fit.used = static_cast<std::size_t>(count);
  }
  if (!(n > 0.0) || !std::isfinite(r1)) return fit;
  law.table.clear();
  law.r1 = r1;
  law.exponent = n;
  fit.ok = true;
  fit.sigma = sigma;
  return fit;
}

CalibrationFit fit_image(const std::vector<CalibrationPair>& all, ImageLaw& law,
                         std::size_t max_pairs) {
  CalibrationFit fit;
  if (all.size() < kMinCalibrationPairs) return fit;
  std::vector<const CalibrationPair*> pairs;
  const std::size_t stride = std::max<std::size_t>(1, (all.size() + max_pairs - 1) / max_pairs);
  for (std::size_t i = 0; i < all.size(); i += stride) pairs.push_back(&all[i]);
  const std::size_t count = pairs.size();

  // The coarse grid scores on at most kGridPairs of them (125 evaluations of the sum).
  std::vector<const CalibrationPair*> grid_pairs;
  const std::size_t grid_stride = std::max<std::size_t>(1, (count + kGridPairs - 1) / kGridPairs);
  for (std::size_t i = 0; i < count; i += grid_stride) grid_pairs.push_back(pairs[i]);

  // e_j = z_j − h_j(θ) with the law's r1 replaced by 0 (r1 enters additively).
  auto residuals_of = [](const std::vector<const CalibrationPair*>& set, const ImageLaw& trial,
                         Residuals& out) {
    out.e.resize(set.size());
    double sum = 0.0;
    for (std::size_t j = 0; j < set.size(); ++j) {
      const CalibrationPair& q = *set[j];
      out.e[j] = q.rssi - q.r1_offset - evaluate_image(trial, 0.0, q.distance_m, q.link).h;
      sum += out.e[j];
    }
    out.mean = sum / static_cast<double>(set.size());
  };
  auto shape_residuals = [&](const ImageLaw& trial, Residuals& out) {
    residuals_of(pairs, trial, out);
  };

  // Coarse grid: r1 = the mean residual, score = mean clipped squared residual about it.
  ImageLaw best = law;
  double best_score = std::numeric_limits<double>::infinity();
  Residuals r;
  const double clip = kClipDb * law.units_per_db;
  for (double gw : kGrid) {
    for (double gf : kGrid) {
      for (double gc : kGrid) {
        ImageLaw trial = law;
        trial.wall_reflection = gw;
        trial.floor_reflection = gf;
        trial.ceiling_reflection = gc;
        residuals_of(grid_pairs, trial, r);
        double score = 0.0;
        for (double e : r.e) {
          const double c = std::min(std::abs(e - r.mean), clip);
          score += c * c;
        }
        if (score < best_score) {
          best_score = score;
          best = trial;
          best.r1 = r.mean;
        }
      }
    }
  }

  // Gauss–Newton (Levenberg-damped) with Huber weights on θ = [r1, Γw, Γf, Γc].
  auto coefficients = [](ImageLaw& l) -> std::array<double*, 3> {
    return {&l.wall_reflection, &l.floor_reflection, &l.ceiling_reflection};
  };
  auto robust_cost = [&](const ImageLaw& trial, double scale, std::vector<double>& e) {
    shape_residuals(trial, r);
    e = r.e;
    double cost = 0.0;
    for (double& v : e) {
      v -= trial.r1;
      const double a = std::abs(v) / scale;
      cost += a <= kHuberK ? 0.5 * a * a : kHuberK * a - 0.5 * kHuberK * kHuberK;
    }
    return cost;
  };
  std::vector<double> e;
  shape_residuals(best, r);
  for (double& v : r.e) v -= best.r1;
  const double scale = std::max(1.4826 * median_abs(r.e), 1e-6);
  double cost = robust_cost(best, scale, e);
  double damping = 1e-3;
  for (int iteration = 0; iteration < kMaxIterations; ++iteration) {
    Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
    Eigen::Vector4d b = Eigen::Vector4d::Zero();
    std::array<std::vector<double>, 3> shifted;
    for (int c = 0; c < 3; ++c) {
      ImageLaw trial = best;
      *coefficients(trial)[static_cast<std::size_t>(c)] += kDerivativeStep;
      shape_residuals(trial, r);
      shifted[static_cast<std::size_t>(c)] = r.e;
    }
    shape_residuals(best, r);
    for (std::size_t j = 0; j < count; ++j) {
      const double ej = r.e[j] - best.r1;
      Eigen::Vector4d J;  // ∂h/∂θ = −∂e/∂θ
      J(0) = 1.0;
      for (int c = 0; c < 3; ++c) {
        J(c + 1) = (r.e[j] - shifted[static_cast<std::size_t>(c)][j]) / kDerivativeStep;
      }
      const double a = std::abs(ej) / scale;
      const double w = a <= kHuberK ? 1.0 : kHuberK / a;
      A += w * J * J.transpose();
      b += w * J * ej;
    }
    bool improved = false;
    for (int attempt = 0; attempt < 8 && !improved; ++attempt) {
      Eigen::Matrix4d D = A;
      D.diagonal() *= 1.0 + damping;
      const Eigen::Vector4d step = D.ldlt().solve(b);
      if (!step.allFinite()) break;
      ImageLaw trial = best;
      trial.r1 += step(0);
      for (int c = 0; c < 3; ++c) {
        double& g = *coefficients(trial)[static_cast<std::size_t>(c)];
        g = std::clamp(g + step(c + 1), -kMaxReflection, kMaxReflection);
      }
      std::vector<double> trial_e;
      const double trial_cost = robust_cost(trial, scale, trial_e);
      if (trial_cost < cost) {
        improved = true;
        const double gain = cost - trial_cost;
        best = trial;
        cost = trial_cost;
        damping = std::max(damping / 3.0, 1e-9);
        if (gain < 1e-6 * cost) iteration = kMaxIterations;  // converged
      } else {
        damping *= 10.0;
      }
    }
    if (!improved) break;
  }
  if (!std::isfinite(best.r1)) return fit;
  shape_residuals(best, r);
  double ss = 0.0;
  for (double v : r.e) ss += (v - best.r1) * (v - best.r1);
  law = best;
  fit.ok = true;
  fit.used = count;
  fit.sigma = std::sqrt(ss / static_cast<double>(count));
  return fit;
}

std::vector<CalibrationPair> pair_with_track(const std::vector<io::RfidRecord>& readings,
                                             const std::vector<TrackPose>& track,
                                             const PairingSite& site, PairingCounts* counts) {
  PairingCounts n;
  std::vector<CalibrationPair> pairs;
  for (const io::RfidRecord& rfid : readings) {
    ++n.readings;
    // The pose pair around the reading (readings need not be in time order).
    const auto after = std::upper_bound(track.begin(), track.end(), rfid.t,
                                        [](double t, const TrackPose& pose) { return t < pose.t; });
    if (after == track.begin() || after == track.end()) {
      ++n.outside_track;
      continue;
    }
    const auto k = static_cast<std::size_t>(after - track.begin()) - 1;
    const site::Tag* tag = site.tags->find(rfid.tag_id);
    if (tag == nullptr) {
      ++n.unknown_tag;
      continue;
    }
    Eigen::Vector3d lever = Eigen::Vector3d::Zero();
    if (site.antennas != nullptr && !site.antennas->empty()) {
      if (rfid.antenna < 0 || static_cast<std::size_t>(rfid.antenna) >= site.antennas->size()) {
        ++n.unknown_antenna;
        continue;
      }
      lever = (*site.antennas)[static_cast<std::size_t>(rfid.antenna)];
    }
    const TrackPose& a = track[k];
    const TrackPose& b = track[k + 1];
    const double f = (rfid.t - a.t) / std::max(b.t - a.t, 1e-9);
    const Eigen::Vector3d p = (1.0 - f) * a.position + f * b.position;
    const double yaw = a.yaw + f * math::angle_difference(b.yaw, a.yaw);
    const double c = std::cos(yaw), s = std::sin(yaw);
    const Eigen::Vector3d antenna(p.x() + c * lever.x() - s * lever.y(),
                                  p.y() + s * lever.x() + c * lever.y(), p.z() + lever.z());
    const double d = std::max((antenna - tag->position_enu).norm(), site.min_distance_m);
    if (d > site.max_range_m) {
      ++n.beyond_range;
      continue;
    }
    CalibrationPair q;
    q.rssi = rfid.rssi;
    q.r1_offset = tag->r1 ? *tag->r1 - site.law_r1 : 0.0;
    q.distance_m = d;
    if (site.road != nullptr) {
      const geo::RoadCoordinates tag_rc = site.road->project(tag->position_enu);
      q.link.tag_offset_m = tag_rc.offset_m;
      q.link.tag_height_m = tag_rc.height_m;
      q.link.antenna_offset_m = site.road->project(antenna).offset_m;
      q.link.antenna_height_m = lever.z();  // the vehicle centre is on the road surface
    }
    pairs.push_back(q);
    ++n.paired;
  }
  if (counts != nullptr) *counts = n;
  return pairs;
}

void SurveyLawOptions::validate() const {
  if (kind == SurveyLawKind::kImage && !image) {
    throw Error("", 0, "image", "the image law needs its carrier and the tunnel geometry");
  }
  if (image) image->validate();
  if (!(auto_min_gain >= 0.0 && auto_min_gain < 1.0)) {
    throw Error("", 0, "auto_min_gain", "expected [0, 1)");
  }
}

LawResiduals law_residuals(const std::vector<CalibrationPair>& pairs, const RssiLaw& law) {
  std::vector<double> e;
  e.reserve(pairs.size());
  for (const CalibrationPair& q : pairs) {
    double h = 0.0, dh = 0.0;
    law.evaluate(q.distance_m, law.r1, h, dh);
    e.push_back(q.rssi - q.r1_offset - h);
  }
  return residual_summary(e);
}

LawResiduals law_residuals(const std::vector<CalibrationPair>& pairs, const ImageLaw& law) {
  std::vector<double> e;
  e.reserve(pairs.size());
  for (const CalibrationPair& q : pairs) {
    e.push_back(q.rssi - q.r1_offset - evaluate_image(law, law.r1, q.distance_m, q.link).h);
  }
  return residual_summary(e);
}

SurveyLaw fit_survey_law(const std::vector<CalibrationPair>& pairs,
                         const SurveyLawOptions& options) {
  options.validate();
  if (pairs.size() < kMinCalibrationPairs) {
    throw Error("", 0, "pairs",
                "a law fit needs at least " + std::to_string(kMinCalibrationPairs) +
                    " readings paired with the reference trajectory, got " +
                    std::to_string(pairs.size()));
  }
  SurveyLaw out;
  out.pairs = pairs.size();
  if (options.image) out.units_per_db = options.image->units_per_db;
  out.distance_fit = fit_log_distance(pairs, out.distance);
  if (out.distance_fit.ok) out.distance_residuals = law_residuals(pairs, out.distance);
  if (options.kind != SurveyLawKind::kLogDistance && options.image) {
    ImageLaw image = *options.image;
    out.image_fit = fit_image(pairs, image);
    if (out.image_fit.ok) {
      out.image = image;
      out.image_residuals = law_residuals(pairs, image);
    }
  }
  char line[200];
  switch (options.kind) {
    case SurveyLawKind::kLogDistance:
      if (!out.distance_fit.ok) {
        throw Error("", 0, "pairs",
                    "the log-distance fit failed (no decrease of RSSI with distance)");
      }
      out.reason = "log-distance law asked for";
      break;
    case SurveyLawKind::kImage:
      if (!out.image) throw Error("", 0, "pairs", "the image-law fit failed");
      out.image_chosen = true;
      out.reason = "image law asked for";
      break;
    case SurveyLawKind::kAuto: {
      const bool image_ok = out.image.has_value();
      if (!out.distance_fit.ok && !image_ok) {
        throw Error("", 0, "pairs", "neither the log-distance nor the image law could be fitted");
      }
      const double limit = (1.0 - options.auto_min_gain) * out.distance_residuals.rms;
      out.image_chosen = image_ok && (!out.distance_fit.ok || out.image_residuals.rms < limit);
      if (!options.image) {
        out.reason = "log-distance law: no carrier / tunnel geometry for the image law";
      } else if (!image_ok) {
        out.reason = "log-distance law: the image-law fit failed";
      } else {
        std::snprintf(line, sizeof line,
                      "%s law: image residual RMS %.3g vs log-distance %.3g (image needs < %.3g, "
                      "%.0f %% better)",
                      out.image_chosen ? "image" : "log-distance", out.image_residuals.rms,
                      out.distance_residuals.rms, limit, 100.0 * options.auto_min_gain);
        out.reason = line;
      }
      break;
    }
  }
  return out;
}

YAML::Node survey_law_config(const SurveyLaw& law) {
  YAML::Node config(YAML::NodeType::Map);
  if (law.image_chosen && law.image) {
    const ImageLaw& l = *law.image;
    config["ranging"]["r1"] = l.r1;
    // The distance law beside the image law (range limit, start seeds) is its direct ray:
    // r1 − 20 u log10 d, i.e. n = 2 in dB, 2u in the dataset's unit.
    config["ranging"]["exponent"] = 2.0 * l.units_per_db;
    YAML::Node image = config["image"];
    image["frequency_mhz"] = l.frequency_hz / 1e6;
    image["wall_reflection"] = l.wall_reflection;
    image["floor_reflection"] = l.floor_reflection;
    image["ceiling_reflection"] = l.ceiling_reflection;
    image["max_order"] = l.max_order;
    image["width_m"] = l.width_m;
    image["height_m"] = l.height_m;
    image["units_per_db"] = l.units_per_db;
    config["rssi_sigma"] = positive_sigma(law.image_residuals, l.units_per_db);
    config["start"]["station_step_m"] = kImageStartStationStepM;
    config["start"]["lateral_step_m"] = kImageStartLateralStepM;
    config["start"]["max_hypotheses"] = kImageStartMaxHypotheses;
    config["imu_timeout_s"] = kImageImuTimeoutS;
    config["lock"]["max_gated"] = kImageLockMaxGated;
  } else {
    config["ranging"]["r1"] = law.distance.r1;
    config["ranging"]["exponent"] = law.distance.exponent;
    config["rssi_sigma"] = positive_sigma(law.distance_residuals, law.units_per_db);
  }
  return config;
}

}  // namespace tagnav::estimators::tight
