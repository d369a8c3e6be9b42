#include "tagnav/io/dataset_summary.hpp"

#include <algorithm>
#include <limits>
#include <string>
#include <unordered_set>
#include <utility>

namespace tagnav::io {

std::string_view to_string(RssiUnit unit) noexcept {
  return unit == RssiUnit::kNormalised255 ? "normalised-255" : "dbm";
}

namespace {
template <class Record>
SensorSummary summarise_sensor(const char* name, const std::vector<Record>& records,
                               const SensorInfo* info) {
  SensorSummary s;
  s.name = name;
  s.present = (info != nullptr && info->present) || !records.empty();
  s.records = records.size();
  s.declared_rate_hz = info != nullptr ? info->rate_hz : 0.0;
  if (!records.empty()) {
    s.t_first = records.front().t;
    s.t_last = records.back().t;
    const double span = s.t_last - s.t_first;
    if (records.size() >= 2 && span > 0.0) {
      s.measured_rate_hz = static_cast<double>(records.size() - 1) / span;
    }
  }
  return s;
}
}  // namespace

DatasetSummary summarise(const Dataset& dataset) {
  DatasetSummary summary;
  const auto& meta = dataset.meta;
  summary.sensors.push_back(summarise_sensor("imu", dataset.imu, &meta.imu));
  summary.sensors.push_back(summarise_sensor("wheel", dataset.wheel, &meta.wheel));
  summary.sensors.push_back(summarise_sensor("compass", dataset.compass, &meta.compass));
  summary.sensors.push_back(summarise_sensor("rfid", dataset.rfid, &meta.rfid));
  // Format version 2 sensors: listed when present, so that a version-1 summary is unchanged.
  for (auto sensor : {summarise_sensor("ranges", dataset.ranges, &meta.ranges),
                      summarise_sensor("gnss", dataset.gnss, &meta.gnss),
                      summarise_sensor("odometry", dataset.odometry, &meta.odometry)}) {
    if (sensor.present) summary.sensors.push_back(std::move(sensor));
  }
  SensorSummary truth = summarise_sensor("groundtruth", dataset.groundtruth, nullptr);
  if (dataset.groundtruth_yaw_derived || dataset.groundtruth_speed_derived) {
    truth.note = std::string(dataset.groundtruth_yaw_derived && dataset.groundtruth_speed_derived
                                 ? "yaw, speed"
                                 : (dataset.groundtruth_yaw_derived ? "yaw" : "speed")) +
                 " derived from positions";
  }
  summary.sensors.push_back(std::move(truth));
  double t_start = std::numeric_limits<double>::infinity();
  double t_end = -std::numeric_limits<double>::infinity();
  for (const auto& sensor : summary.sensors) {
    if (sensor.records == 0) continue;
    t_start = std::min(t_start, sensor.t_first);
    t_end = std::max(t_end, sensor.t_last);
  }
  if (t_start <= t_end) {
    summary.t_start = t_start;
    summary.t_end = t_end;
    summary.duration_s = t_end - t_start;
  }
  summary.tags = dataset.tags.size();
  summary.antennas = meta.antennas.size();
  std::unordered_set<int> antennas;
  std::unordered_set<TagId> tags;
  for (const auto& r : dataset.rfid) {
    antennas.insert(r.antenna);
    tags.insert(r.tag_id);
  }
  summary.rfid_antennas_heard = antennas.size();
  summary.rfid_tags_heard = tags.size();
  summary.rssi_unit = meta.rssi_unit;
  summary.rssi_min = meta.rssi_min;
  summary.rssi_max = meta.rssi_max;
  summary.has_origin = meta.origin.has_value();
  summary.has_road = meta.road.has_value();
  summary.lanes = meta.road ? meta.road->lane_widths_m.size() : 0;
  return summary;
}

}  // namespace tagnav::io
