// Atomic sub-events (paper section 7.1): per sub-event, a naive Bayes
// classifier over trajectory features (orientation, velocity, acceleration,
// relative XY of the interacting object) averaged over a sliding window, and
// an online detector that turns the per-frame posteriors into time intervals
// with confidences.
//
// The vocabulary is open: a sub-event is a row of vocabulary() (its name,
// whether it concerns the ego car alone or one track, which track classes,
// which features) plus labelled data for its classifier; the features are the
// named functions of windowFeatures().
#pragma once

#include "ppd/events/interval.hpp"
#include "ppd/events/observation.hpp"
#include "ppd/json.hpp"

#include <deque>
#include <functional>
#include <map>
#include <string>
#include <unordered_map>
#include <vector>

namespace ppd::ev {

// A feature: a value of the window, with the histogram the classifier keeps.
struct FeatureSpec {
  std::string name;
  double lo, hi;
  int bins;
};
// Every feature a sub-event may use, in a fixed order.
const std::vector<FeatureSpec>& featureSpecs();
int featureIndex(const std::string& name);  // -1 when unknown

struct SubEventSpec {
  std::string name;
  bool per_track = false;              // false: the ego car alone
  std::vector<ObjectClass> classes;    // tracks it applies to (per_track only)
  std::vector<std::string> features;   // names of featureSpecs()
};
// The built-in vocabulary: the paper's nine and the ones the extra events need.
const std::vector<SubEventSpec>& vocabulary();
int subEventIndex(const std::string& name);  // -1 when unknown

// Mean state over the window, the input of every feature.
struct EgoWindow {
  double speed = 0, accel = 0, yaw_rate = 0;
};
struct TrackWindow {
  ObjectClass cls = ObjectClass::Vehicle;
  double x = 0, z = 0, vx = 0, vz = 0;
};
// All features of featureSpecs() for the ego window and (optionally) a track.
void windowFeatures(const EgoWindow& ego, const TrackWindow* track, std::vector<double>& out);

// Naive Bayes over histogram likelihoods (Laplace-smoothed): learns by
// counting, so more data is just more counts.
class NaiveBayes {
 public:
  NaiveBayes() = default;
  explicit NaiveBayes(const std::vector<int>& features);
  // `all` is the full windowFeatures() vector.
  void add(const std::vector<double>& all, bool positive);
  double posterior(const std::vector<double>& all) const;
  long long count(bool positive) const { return n_[positive]; }
  const std::vector<int>& features() const { return features_; }

  Json toJson() const;
  static NaiveBayes fromJson(const Json& j, const std::vector<int>& features);

 private:
  std::vector<int> features_;
  long long n_[2] = {0, 0};
  std::vector<std::vector<long long>> counts_[2];  // per feature, per bin
};

// A detected sub-event: an interval of one sub-event type, for the ego car or
// one track.
struct SubEventInterval {
  int type = 0;
  uint64_t actor = 0;  // track id; 0 for ego sub-events
  ObjectClass actor_class = ObjectClass::None;
  double start = 0, end = 0;
  double confidence = 0;  // mean posterior over the interval
  Interval interval() const { return {start, end}; }
};

struct SubEventSettings {
  double window = 0.5;      // s, sliding window of the features
  double threshold = 0.5;   // posterior above which a window shows the sub-event
  double gap = 0.5;         // s below threshold that ends an interval
  double track_timeout = 1.0;  // s without a track before it is forgotten
};

// The classifiers of the vocabulary, as learned.
struct SubEventModel {
  SubEventSettings settings;
  std::vector<NaiveBayes> classifiers;  // one per vocabulary() row
  SubEventModel();
  Json toJson() const;
  static SubEventModel fromJson(const Json& j);  // throws std::runtime_error
};

// Online: frames in order, intervals out. Per frame the cost is one window
// update per track and one classifier look-up per (sub-event, track).
class SubEventDetector {
 public:
  // With an observer the detector only reports each window's features (for
  // training) and decides nothing. The model must outlive the detector.
  using Observer = std::function<void(int type, uint64_t actor, int64_t centre_frame,
                                      const std::vector<double>& features)>;
  explicit SubEventDetector(const SubEventModel* model, Observer observer = nullptr);

  void push(const FrameObs& frame);
  // Closes every open interval (end of stream).
  void finish();
  // Intervals closed since the last call.
  std::vector<SubEventInterval> takeClosed();
  // Intervals still open, ending at their latest frame above threshold.
  std::vector<SubEventInterval> openIntervals() const;
  // The centre time of the latest window: intervals are known up to it.
  double now() const { return now_; }

 private:
  struct Sample {
    int64_t index;
    double t, speed, accel, yaw_rate;
  };
  struct TrackSample {
    double t, x, z, vx, vz;
  };
  struct Run {  // hysteresis state of one (type, actor)
    bool open = false;
    double start = 0, last_above = 0, sum = 0;
    double unseen = 0;  // s since last_above the track was not observed at all
    int n = 0;
  };
  struct TrackState {
    ObjectClass cls = ObjectClass::Vehicle;
    std::deque<TrackSample> window;
    double sx = 0, sz = 0, svx = 0, svz = 0;
    double last_seen = 0;
    std::vector<Run> runs;
  };
  // `missing`: s since the run's track was last observed (0 for the ego car).
  void step(int type, uint64_t actor, ObjectClass cls, Run& run, double p, double missing = 0);
  void close(int type, uint64_t actor, ObjectClass cls, Run& run);

  const SubEventModel* model_;
  Observer observer_;
  std::deque<Sample> ego_;
  double s_speed_ = 0, s_accel_ = 0, s_yaw_ = 0;
  double now_ = 0;
  double last_frame_t_ = 0;
  std::vector<Run> ego_runs_;
  std::map<uint64_t, TrackState> tracks_;  // ordered: output independent of hashing
  std::vector<SubEventInterval> closed_;
  std::vector<double> features_;
  std::vector<int> ego_types_, track_types_;
};

// Runs a detector over a whole clip.
std::vector<SubEventInterval> detectSubEvents(const SubEventModel& model,
                                              const std::vector<FrameObs>& frames);

}  // namespace ppd::ev
