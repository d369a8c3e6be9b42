// The `song` profile of the simulator (S §6: NWR-01/NWI-01 at 433 MHz, 0-255 RSS, IMU-440, wheel,
// compass). Cited values are the paper's; PROVISIONAL values are calibrated in the open in
// docs/reproduction/song.md.
#include <cmath>

#include "profiles_detail.hpp"
#include "tagnav/math/angles.hpp"

namespace tagnav::sim::detail {

using math::deg_to_rad;

ChannelOptions song_channel() {
  ChannelOptions c;
  c.propagation = PropagationModel::kImage;            // S §3: multipath in the tunnel
  c.unit = io::RssiUnit::kNormalised255;               // S §6.1: RSS normalised to 0-255
  c.normalised_dbm_at_0 = -90.0;                       // PROVISIONAL linear mapping dBm -> 0..255
  c.normalised_dbm_at_255 = -30.0;                     // PROVISIONAL
  c.r1_dbm = -50.0;                                    // PROVISIONAL
  c.max_range_m = 9.0;                                 // S §6.1: maximum measured distance 9 m
  c.sensitivity_dbm = -50.0 - 20.0 * std::log10(9.0);  // about the 9 m free-space level
  c.tx_interval_s = 1.0;                               // S §6: RFID output 1 Hz
  c.image.frequency_hz = 433e6;                        // S §6.1: 417.05-435.9 MHz band
  // PROVISIONAL: as the calibration tunnel below (fitted to S Table 1).
  c.image.wall_reflection = -0.2;
  c.image.floor_reflection = -0.4;
  c.image.ceiling_reflection = -0.2;
  c.image.max_order = 3;
  c.r1_spread_db = 0.5;        // PROVISIONAL: S Table 1 LS-SVM residuals (calibration_channel)
  c.shadowing_sigma_db = 2.0;  // PROVISIONAL
  c.shadowing_decorrelation_m = 3.0;  // PROVISIONAL
  c.fading = FadingModel::kRician;    // PROVISIONAL
  c.rician_k_db = 10.0;               // PROVISIONAL: the image sum carries the specular multipath
  c.quantisation_step = 1.0;          // integer 0..255 readings
  c.tx_jitter_s = 0.02;               // PROVISIONAL
  c.air_time_s = 0.005;               // PROVISIONAL
  c.capture_threshold_db = 6.0;       // PROVISIONAL
  // PROVISIONAL, calibrated (docs/reproduction/song.md run 2): S §6.3.1 "wild values ...
  // RSS measurements severely contaminated with large temporal variations" and §6.3.2
  // "sometimes the tags can fail".
  c.outlier_probability = 0.15;
  c.outlier_sigma_db = 12.0;
  c.dead_tag_fraction = 0.05;
  return c;
}

SensorOptions song_sensors() {
  SensorOptions s;
  s.imu.rate_hz = 100.0;                     // S §6: IMU-440 at 100 Hz
  s.imu.accel_noise_mps2 = 0.1;              // S §6: 0.1 m/s^2 (1 sigma)
  s.imu.gyro_noise_radps = deg_to_rad(0.2);  // S §6: 0.2 deg/s (1 sigma)
  // PROVISIONAL, calibrated (song.md runs 1-3): the residual bias the filters see (none of
  // S's filters estimates biases); 0.02 m/s^2 made DR drift ~0.5 b t^2 = 49 m in a 70 s drive.
  s.imu.accel_bias_mps2 = 0.008;
  s.imu.accel_bias_walk_mps2_per_sqrt_s = 0.0005;
  s.imu.gyro_bias_radps = deg_to_rad(0.05);                   // PROVISIONAL
  s.imu.gyro_bias_walk_radps_per_sqrt_s = deg_to_rad(0.002);  // PROVISIONAL
  s.wheel.rate_hz = 100.0;                                    // S §6: wheel speed 100 Hz
  s.wheel.noise_mps = 0.1;                                    // PROVISIONAL
  // PROVISIONAL, calibrated (song.md run 3): an uncalibrated tyre radius, 3 % +- 1 % per run,
  // the distance-proportional part of S's DR error (6 m over ~130 m in Tables 3 and 4).
  s.wheel.scale_factor_error = 0.03;
  s.wheel.scale_factor_sigma = 0.01;
  s.compass.rate_hz = 10.0;               // S §6: compass 10 Hz
  s.compass.noise_rad = deg_to_rad(1.0);  // PROVISIONAL
  s.compass.bias_rad = deg_to_rad(3.5);   // PROVISIONAL, calibrated (song.md run 1): tunnel steel
  s.compass.disturbance_sigma_rad = deg_to_rad(2.0);  // PROVISIONAL: tunnel steel
  s.compass.disturbance_decorrelation_m = 10.0;       // PROVISIONAL
  return s;
}

MountingHeights song_mounting() {
  return {1.5, 1.0};  // PROVISIONAL: reader on the roof (S §4.1), tags on the tunnel walls
}

}  // namespace tagnav::sim::detail

namespace tagnav::sim {

ChannelOptions calibration_channel(CalibrationSite site) {
  // PROVISIONAL values, fitted so that the generated samples give S Table 1's STD columns
  // (0-255 units): the scatter of the four tags' location means about the location mean
  // (what any learned RSS-distance map cannot remove) ~ S's LS-SVM STD, and the residual of a
  // log-distance fit to the means ~ S's propagation-model STD. Measured (seed 1):
  //   laboratory 3.7 / 8.3 (S: 4.07 / 8.19); outdoor 2.8 / 8.3 (S: 3.13 / 8.28);
  //   tunnel 5.3 / 10.6 (S: 5.52 / 10.43).
  ChannelOptions c = detail::song_channel();
  c.max_range_m = 9.5;        // the protocol measures out to 9 m
  c.sensitivity_dbm = -95.0;  // calibration records whatever the reader reports
  c.r1_spread_db = 0.5;       // the same four tags at every site
  c.propagation = PropagationModel::kImage;
  c.fading = FadingModel::kRician;
  switch (site) {
    case CalibrationSite::kLaboratory:
      // A room 8 m wide and 3 m high with weakly reflecting walls.
      c.image.width_m = 8.0;
      c.image.height_m = 3.0;
      c.image.wall_reflection = c.image.floor_reflection = c.image.ceiling_reflection = -0.25;
      c.shadowing_sigma_db = 0.8;
      c.rician_k_db = 12.0;
      break;
    case CalibrationSite::kOutdoor:
      // Open ground: a two-ray ground reflection only.
      c.image.width_m = 0.0;
      c.image.height_m = 0.0;
      c.image.floor_reflection = -0.52;
      c.shadowing_sigma_db = 0.55;
      c.rician_k_db = 15.0;
      break;
    case CalibrationSite::kTunnel:
      // 6 m wide (S §6.2) and 5 m high.
      c.image.width_m = 6.0;
      c.image.height_m = 5.0;
      c.image.wall_reflection = c.image.ceiling_reflection = -0.2;
      c.image.floor_reflection = -0.4;
      c.shadowing_sigma_db = 1.2;
      c.rician_k_db = 8.0;
      break;
  }
  return c;
}

}  // namespace tagnav::sim
