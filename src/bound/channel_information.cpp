#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include "tagnav/bound/pcrb.hpp"
#include "tagnav/core/error.hpp"
#include "tagnav/math/angles.hpp"
#include "tagnav/sim/profiles.hpp"
#include "tagnav/sim/simulate.hpp"

namespace tagnav::bound {
namespace {

// Defaults for a dataset alone (docs/bound.md "Channel of a dataset"): the togashi profile's
// open-road channel, which a recorded dataset does not describe.
constexpr double kDefaultShadowingDb = 2.0;
constexpr double kDefaultR1SpreadDb = 1.0;
constexpr double kDefaultRicianKDb = 6.0;
constexpr double kDefaultQuantisation = 1.0;  // in the dataset's RSSI unit
constexpr double kDefaultGyroNoiseDegps = 0.2;

// One strict YAML map: every key must be known; errors name file, line and field.
class Section {
 public:
  Section(YAML::Node node, std::string path, std::string prefix)
      : node_(std::move(node)), path_(std::move(path)), prefix_(std::move(prefix)) {
    if (!node_.IsMap()) fail(node_, prefix_.empty() ? "(top)" : prefix_, "expected a map");
  }
  [[noreturn]] void fail(const YAML::Node& at, const std::string& field,
                         const std::string& message) const {
    throw Error(path_, static_cast<std::size_t>(at.Mark().line + 1), field, message);
  }
  void number(const std::string& key, double& value) {
    handled_.push_back(key);
    const YAML::Node v = node_[key];
    if (!v) return;
    try {
      value = v.as<double>();
    } catch (const YAML::Exception&) {
      fail(v, prefix_ + key, "expected a number");
    }
    if (!std::isfinite(value)) fail(v, prefix_ + key, "expected a finite number");
  }
  void boolean(const std::string& key, bool& value) {
    handled_.push_back(key);
    const YAML::Node v = node_[key];
    if (!v) return;
    try {
      value = v.as<bool>();
    } catch (const YAML::Exception&) {
      fail(v, prefix_ + key, "expected true or false");
    }
  }
  std::optional<std::string> text(const std::string& key) {
    handled_.push_back(key);
    const YAML::Node v = node_[key];
    if (!v) return std::nullopt;
    if (!v.IsScalar()) fail(v, prefix_ + key, "expected a name");
    return v.as<std::string>();
  }
  std::optional<Section> map(const std::string& key) {
    handled_.push_back(key);
    const YAML::Node v = node_[key];
    if (!v) return std::nullopt;
    return Section(v, path_, prefix_ + key + ".");
  }
  /// Fails on the first key not read.
  void finish() const {
    for (const auto& item : node_) {
      if (!item.first.IsScalar()) fail(item.first, prefix_, "a key must be a plain name");
      const auto key = item.first.Scalar();
      if (std::find(handled_.begin(), handled_.end(), key) == handled_.end()) {
        fail(item.first, prefix_ + key, "unknown key");
      }
    }
  }

 private:
  YAML::Node node_;
  std::string path_;
  std::string prefix_;
  std::vector<std::string> handled_;
};

void read_channel(Section& c, sim::ChannelOptions& channel) {
  if (const auto profile = c.text("profile")) {
    channel = sim::channel_profile(sim::profile_from_name(*profile));
  }
  if (const auto propagation = c.text("propagation")) {
    if (*propagation == "log_distance") {
      channel.propagation = sim::PropagationModel::kLogDistance;
    } else if (*propagation == "image") {
      channel.propagation = sim::PropagationModel::kImage;
    } else {
      throw Error("", 0, "channel.propagation", "expected log_distance or image");
    }
  }
  c.number("r1_dbm", channel.r1_dbm);
  c.number("r1_spread_db", channel.r1_spread_db);
  c.number("path_loss_exponent", channel.path_loss_exponent);
  c.number("shadowing_sigma_db", channel.shadowing_sigma_db);
  if (const auto fading = c.text("fading")) {
    if (*fading == "none") {
      channel.fading = sim::FadingModel::kNone;
    } else if (*fading == "rayleigh") {
      channel.fading = sim::FadingModel::kRayleigh;
    } else if (*fading == "rician") {
      channel.fading = sim::FadingModel::kRician;
    } else {
      throw Error("", 0, "channel.fading", "expected none, rayleigh or rician");
    }
  }
  c.number("rician_k_db", channel.rician_k_db);
  c.number("quantisation_step", channel.quantisation_step);
  c.number("outlier_probability", channel.outlier_probability);
  c.number("outlier_sigma_db", channel.outlier_sigma_db);
  c.number("outlier_offset_db", channel.outlier_offset_db);
  c.number("normalised_dbm_at_0", channel.normalised_dbm_at_0);
  c.number("normalised_dbm_at_255", channel.normalised_dbm_at_255);
  c.finish();
}

void read_sensors(Section& s, sim::SensorOptions& sensors) {
  if (const auto profile = s.text("profile")) {
    sensors = sim::sensor_profile(sim::profile_from_name(*profile));
  }
  if (auto imu = s.map("imu")) {
    imu->boolean("present", sensors.imu.present);
    imu->number("rate_hz", sensors.imu.rate_hz);
    imu->number("accel_noise_mps2", sensors.imu.accel_noise_mps2);
    imu->number("gyro_noise_radps", sensors.imu.gyro_noise_radps);
    imu->number("accel_bias_mps2", sensors.imu.accel_bias_mps2);
    imu->number("accel_bias_walk_mps2_per_sqrt_s", sensors.imu.accel_bias_walk_mps2_per_sqrt_s);
    imu->number("gyro_bias_radps", sensors.imu.gyro_bias_radps);
    imu->number("gyro_bias_walk_radps_per_sqrt_s", sensors.imu.gyro_bias_walk_radps_per_sqrt_s);
    imu->finish();
  }
  if (auto wheel = s.map("wheel")) {
    wheel->boolean("present", sensors.wheel.present);
    wheel->number("rate_hz", sensors.wheel.rate_hz);
    wheel->number("noise_mps", sensors.wheel.noise_mps);
    wheel->number("scale_factor_error", sensors.wheel.scale_factor_error);
    wheel->number("scale_factor_sigma", sensors.wheel.scale_factor_sigma);
    wheel->finish();
  }
  if (auto compass = s.map("compass")) {
    compass->boolean("present", sensors.compass.present);
    compass->number("rate_hz", sensors.compass.rate_hz);
    compass->number("noise_rad", sensors.compass.noise_rad);
    compass->number("bias_rad", sensors.compass.bias_rad);
    compass->number("bias_sigma_rad", sensors.compass.bias_sigma_rad);
    compass->number("disturbance_sigma_rad", sensors.compass.disturbance_sigma_rad);
    compass->number("disturbance_decorrelation_m", sensors.compass.disturbance_decorrelation_m);
    compass->finish();
  }
  s.finish();
}

}  // namespace

ChannelInformation channel_information(const sim::Scenario& scenario) {
  ChannelInformation info;
  info.channel = scenario.channel;
  info.sensors = scenario.sensors;
  info.antennas = scenario.vehicle.antennas;
  info.road = sim::scenario_road_spec(scenario);
  info.r1_known = scenario.channel.write_tag_r1;
  info.source = "scenario " + scenario.name;
  return info;
}

ChannelInformation channel_information(const io::Dataset& dataset) {
  ChannelInformation info;
  auto& c = info.channel;
  c.propagation = sim::PropagationModel::kLogDistance;
  c.unit = dataset.meta.rssi_unit;
  c.r1_spread_db = kDefaultR1SpreadDb;
  c.shadowing_sigma_db = kDefaultShadowingDb;
  c.fading = sim::FadingModel::kRician;
  c.rician_k_db = kDefaultRicianKDb;
  c.quantisation_step = kDefaultQuantisation;
  const auto& meta = dataset.meta;
  if (meta.rfid.noise_sigma > 0.0) {
    // dataset.yaml states the RSSI noise in the RSSI unit: it replaces the shadowing.
    c.shadowing_sigma_db = meta.rfid.noise_sigma;
    if (c.unit == io::RssiUnit::kNormalised255) {
      c.shadowing_sigma_db *= (c.normalised_dbm_at_255 - c.normalised_dbm_at_0) / 255.0;
    }
  }
  auto& s = info.sensors;
  s.imu.present = !dataset.imu.empty();
  if (meta.imu.rate_hz > 0.0) s.imu.rate_hz = meta.imu.rate_hz;
  s.imu.accel_noise_mps2 = meta.imu.noise_sigma;
  s.imu.gyro_noise_radps = math::deg_to_rad(kDefaultGyroNoiseDegps);
  s.wheel.present = !dataset.wheel.empty();
  if (meta.wheel.rate_hz > 0.0) s.wheel.rate_hz = meta.wheel.rate_hz;
  s.wheel.noise_mps = meta.wheel.noise_sigma;
  s.compass.present = !dataset.compass.empty();
  if (meta.compass.rate_hz > 0.0) s.compass.rate_hz = meta.compass.rate_hz;
  s.compass.noise_rad = meta.compass.noise_sigma;
  bool all_r1 = !dataset.tags.tags().empty();
  for (const auto& tag : dataset.tags.tags()) all_r1 = all_r1 && tag.r1.has_value();
  info.r1_known = all_r1;
  info.source = "dataset defaults";
  return info;
}

ChannelInformation read_channel_information(const std::string& path, ChannelInformation base) {
  std::ifstream in(path);
  if (!in) throw Error(path, 0, "", "cannot open the bound configuration file");
  std::stringstream text;
  text << in.rdbuf();
  YAML::Node root;
  try {
    root = YAML::Load(text.str());
  } catch (const YAML::Exception& e) {
    throw Error(path, static_cast<std::size_t>(e.mark.line + 1), "", e.msg);
  }
  if (!root || root.IsNull()) return base;
  Section top(root, path, "");
  try {
    if (auto channel = top.map("channel")) read_channel(*channel, base.channel);
    if (auto sensors = top.map("sensors")) read_sensors(*sensors, base.sensors);
    top.boolean("r1_known", base.r1_known);
    top.finish();
    base.channel.validate();
    base.sensors.validate();
  } catch (const Error& e) {
    if (e.where().file.empty()) {
      const Issue& issue = e.issues().front();
      throw Error(path, issue.where.line, issue.where.field, issue.message);
    }
    throw;
  }
  base.source = "config " + path;
  return base;
}

}  // namespace tagnav::bound
