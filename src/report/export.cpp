#include "tagnav/report/export.hpp"

#include <charconv>
#include <cmath>
#include <istream>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>

#include "tagnav/core/error.hpp"

namespace tagnav::report {
namespace {

constexpr double kMinSpeedForHeading = 0.1;  // [m/s] below this the velocity direction is noise

void fill_missing_yaw_from_track(std::vector<TumPose>& poses, const std::vector<bool>& known) {
  for (std::size_t i = 0; i < poses.size(); ++i) {
    if (known[i]) continue;
    const std::size_t a = i + 1 < poses.size() ? i : (i > 0 ? i - 1 : i);
    const std::size_t b = a + 1 < poses.size() ? a + 1 : a;
    const Eigen::Vector3d d = poses[b].position - poses[a].position;
    poses[i].yaw = d.head<2>().norm() > 0 ? std::atan2(d.y(), d.x()) : 0.0;
  }
}

std::string number(double value) {
  char buffer[32];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, end);
}

}  // namespace

std::vector<TumPose> tum_poses(const std::vector<estimators::Estimate>& estimates) {
  std::vector<TumPose> poses;
  std::vector<bool> known;
  for (const auto& estimate : estimates) {
    TumPose pose{estimate.t, estimate.position, 0.0};
    bool has = false;
    if (estimate.has_yaw) {
      pose.yaw = estimate.yaw;
      has = true;
    } else if (estimate.has_velocity && estimate.velocity.norm() >= kMinSpeedForHeading) {
      pose.yaw = std::atan2(estimate.velocity.y(), estimate.velocity.x());
      has = true;
    }
    poses.push_back(pose);
    known.push_back(has);
  }
  fill_missing_yaw_from_track(poses, known);
  return poses;
}

std::vector<TumPose> tum_poses(const std::vector<io::GroundTruthRecord>& truth) {
  std::vector<TumPose> poses;
  for (const auto& record : truth) poses.push_back({record.t, record.position, record.yaw});
  return poses;
}

void write_tum(std::ostream& out, const std::vector<TumPose>& poses) {
  out << "# timestamp tx ty tz qx qy qz qw (ENU metres; rotation about z by yaw)\n";
  for (const auto& pose : poses) {
    // A rotation by yaw about z: q = (0, 0, sin(yaw/2), cos(yaw/2)).
    out << number(pose.t) << ' ' << number(pose.position.x()) << ' ' << number(pose.position.y())
        << ' ' << number(pose.position.z()) << " 0 0 " << number(std::sin(pose.yaw / 2)) << ' '
        << number(std::cos(pose.yaw / 2)) << '\n';
  }
}

std::vector<TumPose> read_tum(std::istream& in, const std::string& source_name) {
  std::vector<TumPose> poses;
  std::string line;
  std::size_t line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    double v[8];
    for (int i = 0; i < 8; ++i) {
      if (!(fields >> v[i]) || !std::isfinite(v[i])) {
        throw Error(source_name, line_number, "column " + std::to_string(i + 1),
                    "expected 8 finite numbers: t x y z qx qy qz qw");
      }
    }
    const double norm = std::sqrt(v[4] * v[4] + v[5] * v[5] + v[6] * v[6] + v[7] * v[7]);
    if (norm < 1e-9) throw Error(source_name, line_number, "qw", "zero quaternion");
    // Yaw of the quaternion's rotation (ZYX convention).
    const double qx = v[4] / norm, qy = v[5] / norm, qz = v[6] / norm, qw = v[7] / norm;
    const double yaw = std::atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz));
    poses.push_back({v[0], Eigen::Vector3d(v[1], v[2], v[3]), yaw});
  }
  return poses;
}

void write_geojson(std::ostream& out, const std::vector<estimators::Estimate>& estimates,
                   const geo::LocalFrame& frame, const std::string& name) {
  using nlohmann::json;
  json line = json::array();
  json features = json::array();
  for (const auto& estimate : estimates) {
    const Eigen::Vector3d llh = frame.to_geodetic(estimate.position);
    const json coordinates = {llh.y(), llh.x(), llh.z()};  // GeoJSON: [longitude, latitude, height]
    line.push_back(coordinates);
    json properties = {{"t", estimate.t}, {"name", name}};
    if (estimate.lane >= 0) {
      properties["lane"] = estimate.lane;
      properties["lane_prob"] = estimate.lane_prob;
    }
    features.push_back({{"type", "Feature"},
                        {"geometry", {{"type", "Point"}, {"coordinates", coordinates}}},
                        {"properties", properties}});
  }
  if (line.size() >= 2) {
    features.insert(features.begin(),
                    json{{"type", "Feature"},
                         {"geometry", {{"type", "LineString"}, {"coordinates", line}}},
                         {"properties", {{"name", name}}}});
  }
  out << json{{"type", "FeatureCollection"}, {"features", features}}.dump() << '\n';
}

}  // namespace tagnav::report
