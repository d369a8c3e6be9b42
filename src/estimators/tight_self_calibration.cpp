// `tight`: the offline site self-calibration (TightOptions::SelfCalibration, issue 14 item 6):
// an EM loop over the RSSI law inside one drive. E step: the smoothed drive with the current
// law; M step: the law refitted to the readings against the smoothed antenna positions
// (tight_calibration.hpp); then the whole drive again with it. No ground truth is used.
#include <algorithm>
#include <cmath>
#include <variant>

#include "tagnav/estimators/tight_calibration.hpp"
#include "tagnav/geo/road.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/math/angles.hpp"
#include "tagnav/site/tag_database.hpp"
#include "tight_impl.hpp"

namespace tagnav::estimators {
namespace {

// The readings of `events` paired with the antenna positions of `track` (interpolated at
// each reading's time), within max_range_m. With a road, the link's road coordinates too
// (for the image law).
std::vector<tight::CalibrationPair> pair_readings(const std::vector<io::Event>& events,
                                                  const std::vector<Estimate>& track,
                                                  const EstimatorContext& context,
                                                  double max_range_m, double law_r1,
                                                  double min_distance_m) {
  std::vector<tight::CalibrationPair> pairs;
  if (track.size() < 2) return pairs;
  std::size_t k = 0;
  for (const io::Event& event : events) {
    const auto* rfid = std::get_if<io::RfidRecord>(&event);
    if (rfid == nullptr) continue;
    while (k + 1 < track.size() && track[k + 1].t <= rfid->t) ++k;
    if (k + 1 >= track.size() || rfid->t < track[k].t) continue;
    const site::Tag* tag = context.tags->find(rfid->tag_id);
    if (tag == nullptr) continue;
    Eigen::Vector3d lever = Eigen::Vector3d::Zero();
    if (context.meta != nullptr && !context.meta->antennas.empty()) {
      if (rfid->antenna < 0 ||
          static_cast<std::size_t>(rfid->antenna) >= context.meta->antennas.size()) {
        continue;
      }
      lever = context.meta->antennas[static_cast<std::size_t>(rfid->antenna)];
    }
    const Estimate& a = track[k];
    const Estimate& b = track[k + 1];
    const double f = (rfid->t - a.t) / std::max(b.t - a.t, 1e-9);
    const Eigen::Vector3d p = (1.0 - f) * a.position + f * b.position;
    const double yaw = a.yaw + f * math::angle_difference(b.yaw, a.yaw);
    const Eigen::Vector3d antenna(p.x() + std::cos(yaw) * lever.x() - std::sin(yaw) * lever.y(),
                                  p.y() + std::sin(yaw) * lever.x() + std::cos(yaw) * lever.y(),
                                  p.z() + lever.z());
    const double d = std::max((antenna - tag->position_enu).norm(), min_distance_m);
    if (d > max_range_m) continue;
    tight::CalibrationPair q;
    q.rssi = rfid->rssi;
    q.r1_offset = tag->r1 ? *tag->r1 - law_r1 : 0.0;
    q.distance_m = d;
    if (context.road != nullptr) {
      const geo::RoadCoordinates tag_rc = context.road->project(tag->position_enu);
      const geo::RoadCoordinates antenna_rc = context.road->project(antenna);
      q.link.tag_offset_m = tag_rc.offset_m;
      q.link.tag_height_m = tag_rc.height_m;
      q.link.antenna_offset_m = antenna_rc.offset_m;
      q.link.antenna_height_m = lever.z();  // the vehicle centre is on the road surface
    }
    pairs.push_back(q);
  }
  return pairs;
}

}  // namespace

void TightEstimator::self_calibrate(std::vector<Estimate>& track) {
  // E step: the smoothed drive with the current law (`track`); M step: refit the law to it.
  for (int pass = 0; pass < options_.self_calibration.passes; ++pass) {
    tight::RssiLaw law = impl_->law;
    std::optional<tight::ImageLaw> image = impl_->image;
    const double r1 = image ? image->r1 : law.r1;
    const std::vector<tight::CalibrationPair> pairs = pair_readings(
        events_, track, context(), options_.ranging.max_range_m, r1, law.min_distance_m);
    const tight::CalibrationFit fit =
        image ? tight::fit_image(pairs, *image) : tight::fit_log_distance(pairs, law);
    if (!fit.ok) break;
    // The whole drive again, as received (the same checks and reorder window), with the
    // refitted law.
    TightOptions once = options_;
    once.self_calibration.passes = 0;
    TightEstimator next(context(), once);
    next.impl_->law = law;
    next.impl_->image = image;
    std::vector<Estimate> next_track;
    for (const io::Event& event : events_) next.process(event, next_track);
    next.finish(next_track);
    if (next_track.empty()) break;  // the new law found no start: keep the previous pass
    impl_ = std::move(next.impl_);
    impl_->owner = this;
    adopt_summary(next.summary());  // the accounting of the pass whose estimates are out
    track = std::move(next_track);
  }
  events_.clear();
}

}  // namespace tagnav::estimators
