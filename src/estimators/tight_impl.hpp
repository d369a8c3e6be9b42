#pragma once
// Private to the `tight` sources (docs/methods/tight.md): the state of one run of the
// estimator. Its members are defined by concept — the phases, epochs and outputs in
// tight.cpp, sensor rows and the road in tight_sensors.cpp, the start in tight_search.cpp,
// the self-calibration re-runs in tight_self_calibration.cpp. The event checks, the reorder
// window, the epoch schedule and the accounting are the event pipeline's (owner).

#include <deque>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "tagnav/estimators/tight.hpp"
#include "tagnav/estimators/tight_filter.hpp"
#include "tagnav/estimators/tight_image.hpp"
#include "tagnav/estimators/tight_lanes.hpp"
#include "tagnav/estimators/tight_model.hpp"
#include "tagnav/io/records.hpp"

namespace tagnav::estimators {

struct TightEstimator::Impl {
  struct RoadInfo {
    bool valid = false;
    Eigen::Vector2d at = Eigen::Vector2d::Zero();
    double height_m = 0.0;
    double gradient = 0.0;
    double heading_rad = 0.0;
    tight::RoadFrame frame;  // centreline point and left normal (image law)
  };
  struct Hypothesis {
    tight::TightFilter filter;
    RoadInfo road;
    int id = 0;  // which hypothesis of its search (TightOptions::Start::confirm_tags)
  };
  struct Reading {
    tight::RssiReading reading;
    double sigma = 1.0;
    std::size_t tag_index = 0;  // into context.tags->tags()
  };
  struct TagRoad {  // a tag's road coordinates (image law)
    double offset_m = 0.0;
    double height_m = 0.0;
  };
  enum class Phase { kWaiting, kGathering, kSearching, kCommitted };

  using State = tight::State;
  using StateMatrix = tight::StateMatrix;

  TightEstimator* owner;  // the pipeline: accounting and publishing go through it
  EstimatorContext context;
  TightOptions options;
  tight::RssiLaw law;
  std::optional<tight::ImageLaw> image;  // the image law of the rows, when configured
  std::vector<TagRoad> tag_road;         // per tag of context.tags->tags(), image law only
  double gate_nis = 0.0;
  Phase phase = Phase::kWaiting;
  std::vector<Hypothesis> bank;
  double t_filter = 0.0;
  double t_search = 0.0;  // when the current search began
  std::optional<double> commit_time;
  std::optional<io::ImuRecord> imu;
  // When the committed filter last turned against the road (RoadConstraint::
  // heading_release_radps) [s].
  double turned_t = -std::numeric_limits<double>::infinity();
  std::optional<double> wheel;
  std::optional<double> compass;
  std::optional<io::OdometryRecord> odometry;  // the latest odometry sample (use_odometry)
  // The start's look-ahead: from the first usable reading, the events and the epochs of
  // start.window_s are held, then replayed on the laid hypotheses (replay).
  struct Gathered {
    bool epoch = false;  // an output epoch at `t`, else `event`
    double t = 0.0;
    io::Event event;
  };
  std::vector<Gathered> gathered;
  std::vector<Estimate> replayed;  // estimates of a replay run from an event hook, not yet out
  // Standstill (TightOptions::ZeroVelocity).
  struct StillSample {
    double t = 0.0;
    double accel_x_mps2 = 0.0;
    double gyro_z_radps = 0.0;
  };
  std::deque<StillSample> still_window;  // IMU samples of the last imu_window_s
  std::optional<double> wheel_t;         // time of the last wheel sample used
  bool stationary = false;               // the car is stopped (wheel or IMU detector)
  // Lock monitor (TightOptions::Lock).
  std::deque<double> gated_times;  // gated RSSI rows of the committed filter, last window_s
  std::deque<double> row_times;    // all its RSSI rows, last window_s (scan, learnt share)
  bool lost_lock = false;          // set by watch_lock, acted on by handle
  // The last trip's burst (gated rows, rows in its window) and the false alarms' mean gated
  // share (TightOptions::Lock::learn_outlier_share).
  std::pair<double, double> trip_burst{0.0, 0.0};
  std::optional<double> outlier_share;
  int false_alarms = 0;
  std::optional<double> last_rssi_t;  // the committed filter's last RSSI reading (outage_s)
  // The packet screen (TightOptions::Outliers): the committed filter's readings of one
  // transmission (one tag, one time), held until the packet is complete.
  std::vector<io::RfidRecord> packet;
  void flush_packet();
  // A filter of this run (the smoother's lag bookkeeping only when something smooths).
  tight::TightFilter make_filter(const State& x, const StateMatrix& P) const;
  // The error a reading shares with the tag's other readings (TightOptions::Correlated).
  std::optional<tight::SharedError> shared_error(const Reading& r) const;
  // The error a compass reading shares with its neighbours (TightOptions::CompassDisturbance).
  std::optional<tight::SharedError> compass_error() const;
  // Fringe scan (TightOptions::Lock::scan_*): offsets from the committed estimate in road
  // axes (along, across) and their forgotten robust costs.
  std::vector<Eigen::Vector2d> scan_offsets;  // [0] = (0, 0), the estimate itself
  std::vector<double> scan_cost;
  double scan_t = 0.0;                // time of the last scored reading
  double scan_since = 0.0;            // when the costs were last reset
  std::optional<double> scan_commit;  // the commit the costs belong to
  int scan_shifts = 0;
  int scan_count = 0;  // readings seen by the scan (scan_every)
  int relocalisations = 0;
  int held_commits = 0;      // re-searches that committed the held filter (Lock::keep_held)
  long linearised_rows = 0;  // RSSI rows predicted by sigma points (TightOptions::Linearisation)
  // Outputs.
  std::vector<tight::EpochRecord> records;  // committed filter's epochs (smooth / lag)
  std::optional<tight::LaneHmm> lane_hmm;
  std::optional<double> last_lane_t;

  Impl(TightEstimator* pipeline, const EstimatorContext& c, const TightOptions& o);

  // Config r1 / exponent: the log-distance law; else a ranging model's forward map; else
  // T Table V / eq. (1) on dBm data. Non-dBm data without either is an error.
  void resolve_law();
  // The image law (TightOptions::Image): the cross-section from the road unless given.
  void resolve_image();

  // --- accounting (the pipeline's RunSummary) ---------------------------------------------------
  void reject(const char* reason) { owner->reject(reason); }
  void ignore(const char* reason) { owner->ignore(reason); }
  void use() { owner->accept(); }

  // --- the road under a hypothesis ---------------------------------------------------------------
  void refresh_road(Hypothesis& h);

  // The road-surface constraint (TightOptions::RoadConstraint): pseudo-measurements, not
  // events, so nothing to account for.
  void constrain_to_road(Hypothesis& h);
  bool turning_against_road(const Hypothesis& h, double station_m, bool forward);

  tight::ImuInput input_for(Hypothesis& h);

  void advance(double t);

  // --- epochs --------------------------------------------------------------------------------
  // One output epoch (EventPipeline::on_epoch): held while gathering, without fix while
  // waiting or searching (the bank is still moved and constrained), else the committed
  // filter's, through on_record.
  void epoch(double t, std::vector<Estimate>& out);

  void on_record(const tight::EpochRecord& record, std::vector<Estimate>& out);

  void emit(double t, const State& x, const StateMatrix& P, int signals,
            std::vector<Estimate>& out);

  // --- readings --------------------------------------------------------------------------------
  std::optional<Reading> convert(const io::RfidRecord& rfid);

  tight::RowNoise rssi_noise(double sigma) const;
  tight::RowNoise plain_noise(double sigma, bool angle = false) const;

  // One row on every hypothesis; accounting of the event by the committed filter's outcome.
  template <class Predict>
  void update_all(Predict predict, double z, const tight::RowNoise& noise, bool rssi,
                  const char* gated_reason, const tight::SharedError* shared = nullptr);

  void on_rfid(const io::RfidRecord& rfid);
  // The RSSI prediction of a reading at a state and its road (distance or image law).
  auto rssi_prediction(const Reading& r);
  void apply_rssi(const Reading& r, const io::RfidRecord& rfid);

  void on_wheel(const io::WheelRecord& record);

  void on_compass(const io::CompassRecord& record);

  void on_imu(const io::ImuRecord& record);
  void zero_velocity(Hypothesis& h);
  void detect_stillness(const io::ImuRecord& record);
  void watch_lock();
  // The fringe scan of one reading (committed, scan on): scores the offsets with the
  // filter's innovation σ and moves the filter when one dominates the estimate.
  template <class PredictAt>
  void scan_lock(Hypothesis& h, PredictAt predict_at, double z, const tight::RowNoise& noise);

  // Searches the position again around the committed estimate (speed, heading and sensor
  // errors kept): stations within ±lock.search_m, lateral positions across the road.
  void relocalise(double t);

  // --- starting ---------------------------------------------------------------------------------
  StateMatrix bias_covariance() const;

  void start_known(double t, const TightOptions::Initial& init);
  // The start from a GNSS fix: its position and σ, its course / speed when it has them.
  void start_from_fix(const io::GnssRecord& fix);
  void on_gnss(const io::GnssRecord& fix);
  void on_odometry(const io::OdometryRecord& record);
  void on_range(const io::RangeRecord& record);

  // Lays the hypotheses at time t_first from the gathered readings.
  bool start_search(double t_first, const std::vector<io::Event>& window);

  // Prunes the bank and commits when one hypothesis dominates its best distinct rival.
  void review(double t);
  // Two hypotheses in one wheel-scale class (Start::scale_step; always, without it).
  [[nodiscard]] bool same_scale_class(const State& a, const State& b) const;
  // Start::basin_m: the moments of the leader's basin when it dominates the bank (review).
  [[nodiscard]] std::optional<std::pair<State, StateMatrix>> dominant_basin() const;
  // The committed winner's wheel scale back to its prior (TightOptions::Start::
  // reopen_scale_sigma), the speed to the wheel's.
  void reopen_heading(Hypothesis& h) const;
  void reopen_scale(Hypothesis& h) const;
  // Whether the leader's margin has held over Start::confirm_tags further tags (it starts
  // the count when the leader is new).
  bool confirmed();
  // TightOptions::Start::scale_bank_step: the committed winner as three scale hypotheses,
  // and their review after each RSSI row of the committed phase.
  void open_scale_bank();
  void review_scale_bank();
  // TightOptions::Start::offset_bank_m: the committed winner as along-track position
  // hypotheses, and their review after each RSSI row of the committed phase (the leader to
  // the front: it is the output).
  void open_offset_bank();
  void review_offset_bank();
  int restarts = 0;
  // TightOptions::Start::confirm_tags: whether the search is a start search, the leader
  // whose margin is being confirmed, the tag that gave it and the further tags read since.
  bool start_searching = false;
  double searched_m = 0.0;  // distance the search's leader travelled (Start::max_wait_m)
  double searched_t = 0.0;  // time of the last review that integrated it
  std::optional<int> confirming;
  // A re-search's member that is the lost filter itself (TightOptions::Lock::keep_held): its id.
  std::optional<int> held_id;
  std::optional<io::TagId> confirm_tag;
  std::vector<io::TagId> confirm_tags_seen;
  std::optional<io::TagId> last_tag;  // the tag of the latest RSSI reading applied

  // --- the phases ----------------------------------------------------------------------------
  void handle(const io::Event& event);

  // Before any filter exists: remember the latest sensor values; the first usable reading
  // opens the gathering window.
  void wait(const io::Event& event);

  // One checked event in time order (from the pipeline's hooks).
  void process(const io::Event& event);

  // Lays the hypotheses from the gathered events and replays them (and their epochs) on the
  // bank; estimates go to `out`.
  void replay(std::vector<Estimate>& out);

  // The gathered events and epochs had no filter: before initialisation / without fix.
  void drop_gathered(std::vector<Estimate>& out);

  void wait_accounted(const io::Event& event);

  // End of input (EventPipeline::on_finish): a pending replay, then the smoother.
  void finish(std::vector<Estimate>& out);

  // RunSummary::not_started_reason.
  [[nodiscard]] std::string not_started_reason() const;

  void smooth_lanes(std::vector<Estimate>& estimates) const;
};

}  // namespace tagnav::estimators
