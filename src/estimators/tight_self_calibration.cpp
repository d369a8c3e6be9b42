// `tight`: the offline site self-calibration (TightOptions::SelfCalibration, issue 14 item 6):
// an EM loop over the RSSI law inside one drive. E step: the smoothed drive with the current
// law; M step: the law refitted to the readings against the smoothed antenna positions
// (tight_calibration.hpp); then the whole drive again with it. No ground truth is used.
#include <variant>

#include "tagnav/estimators/tight_calibration.hpp"
#include "tagnav/io/dataset.hpp"
#include "tagnav/site/tag_database.hpp"
#include "tight_impl.hpp"

namespace tagnav::estimators {
namespace {

// The readings of `events` paired with the antenna positions of `track` (interpolated at
// each reading's time), within max_range_m; with a road, the link's road coordinates too
// (for the image law). The survey's pairing (tight::pair_with_track) on the smoothed track.
std::vector<tight::CalibrationPair> pair_readings(const std::vector<io::Event>& events,
                                                  const std::vector<Estimate>& track,
                                                  const EstimatorContext& context,
                                                  double max_range_m, double law_r1,
                                                  double min_distance_m) {
  if (track.size() < 2) return {};
  std::vector<io::RfidRecord> readings;
  for (const io::Event& event : events) {
    if (const auto* rfid = std::get_if<io::RfidRecord>(&event)) readings.push_back(*rfid);
  }
  std::vector<tight::TrackPose> poses;
  poses.reserve(track.size());
  for (const Estimate& e : track) poses.push_back({e.t, e.position, e.yaw});
  tight::PairingSite site;
  site.tags = context.tags;
  site.antennas = context.meta != nullptr ? &context.meta->antennas : nullptr;
  site.road = context.road;
  site.max_range_m = max_range_m;
  site.law_r1 = law_r1;
  site.min_distance_m = min_distance_m;
  return tight::pair_with_track(readings, poses, site);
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
