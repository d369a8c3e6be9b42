// The `togashi` profile of the simulator (T Table IV: NIRE-Type2 tags, 312 MHz, IMU-Z Lite at 30
// Hz). Cited values are the paper's; PROVISIONAL values are calibrated in the open in
// docs/reproduction/togashi.md.
#include <cmath>

#include "profiles_detail.hpp"
#include "tagnav/math/angles.hpp"

namespace tagnav::sim::detail {

using math::deg_to_rad;

ChannelOptions togashi_channel() {
  ChannelOptions c;
  c.propagation = PropagationModel::kLogDistance;
  c.r1_dbm = -70.0;                                     // T Table V: -70 dBm <-> 1.0 m
  c.path_loss_exponent = 2.0;                           // T eq. (1): free-space law, n = 2
  c.max_range_m = 40.0;                                 // T Table IV: communication distance 40 m
  c.sensitivity_dbm = -70.0 - 20.0 * std::log10(40.0);  // consistent with 40 m at n = 2
  c.tx_interval_s = 3.0;              // T Table IV: transmission interval 3 s (fixed)
  c.image.frequency_hz = 312e6;       // T Table IV: 312 MHz
  c.r1_spread_db = 1.0;               // PROVISIONAL: tag-to-tag spread
  c.shadowing_sigma_db = 2.0;         // PROVISIONAL
  c.shadowing_decorrelation_m = 5.0;  // PROVISIONAL
  c.fading = FadingModel::kRician;    // PROVISIONAL: line of sight to roadside tags
  c.rician_k_db = 6.0;                // PROVISIONAL
  c.quantisation_step = 1.0;          // PROVISIONAL: 1 dB RSSI resolution (T Table V steps)
  c.tx_jitter_s = 0.05;               // PROVISIONAL: tag clock jitter
  // Calibrated (docs/reproduction/togashi.md, "Calibration"): packet air time 13 ms (e.g.
  // 16 bytes at 9.6 kbit/s; pure-ALOHA peak 1 / (2 e 13 ms) = 14 packets/s) with FSK capture
  // at 3 dB, so the decoded packets per 1 s estimation saturate with tag density at a
  // maximum of about 33 (T Fig. 8; backstreet, 5 seeds: per-run max 31-36 at 0.25-0.5 m).
  // 16.7 ms gave a maximum of 28; with 10 dB or pure ALOHA (inf) the rate collapses at
  // 0.25 m instead of saturating.
  c.air_time_s = 0.013;
  c.capture_threshold_db = 3.0;
  return c;
}

SensorOptions togashi_sensors() {
  SensorOptions s;
  s.imu.rate_hz = 30.0;                           // T Table IV: 1/30 s
  s.imu.accel_noise_mps2 = 0.05;                  // PROVISIONAL (IMU-Z Lite figures not given)
  s.imu.gyro_noise_radps = deg_to_rad(0.2);       // PROVISIONAL
  s.imu.accel_bias_mps2 = 0.02;                   // PROVISIONAL
  s.imu.accel_bias_walk_mps2_per_sqrt_s = 0.001;  // PROVISIONAL
  s.imu.gyro_bias_radps = deg_to_rad(0.05);       // PROVISIONAL
  s.imu.gyro_bias_walk_radps_per_sqrt_s = deg_to_rad(0.002);  // PROVISIONAL
  s.wheel.present = false;  // T uses the gyro/acceleration sensor only
  s.compass.present = false;
  return s;
}

MountingHeights togashi_mounting() {
  return {0.5, 0.0};  // PROVISIONAL: antennas low on the body, tags on the road
}

}  // namespace tagnav::sim::detail
