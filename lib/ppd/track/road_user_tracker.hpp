// The tracking component as ppdtrack runs it (paper section 6): the
// multi-object tracker on each frame's detections, and for every track the
// detector missed a visual tracker built from its last detection, the
// partition-based histogram tracker for pedestrians and the HSV template
// for vehicles (and cyclists). Road positions and velocities come from the
// tracks' ground filters, in the drive frame given the ego poses.
//
// A model is built from the frame at a track's first detection and rebuilt
// from a later one every `model_refresh` frames, so it follows slow changes
// of appearance; a track without a detection is
// searched for near its predicted box, and a find good enough
// (VisualTrackerParams::min_confidence, most of the box in the frame)
// measures it like a detection that does not count towards confirming it,
// unless the place is another track's (its detection or an earlier find).
// A Tentative pedestrian is searched on a frame the detector saw only if
// the detector found it on the search before (`tentative_bridge`): one
// missed detection does not end it, two in a row do. A Tentative vehicle
// is not: a miss there removes it.
#pragma once

#include "ppd/track/flatness.hpp"
#include "ppd/track/multi_object_tracker.hpp"
#include "ppd/track/visual_trackers.hpp"

#include <memory>
#include <unordered_map>
#include <vector>

namespace ppd::track {

// The pixels of one frame, region by region, as BGR: a caller whose frames
// are YUV converts only the regions asked for.
class FrameRegions {
 public:
  virtual ~FrameRegions() = default;
  virtual cv::Size size() const = 0;
  // BGR 8-bit pixels of `r` (inside size()); valid until the next call.
  virtual cv::Mat bgr(const cv::Rect& r) = 0;
  // A copy of the grey (luma) pixels of `r` (inside size()) in `out`; by
  // default from bgr(). A caller with a luma plane copies it.
  virtual void grey(const cv::Rect& r, cv::Mat& out);
};

// A BGR cv::Mat as FrameRegions.
class MatRegions : public FrameRegions {
 public:
  explicit MatRegions(const cv::Mat& bgr) : bgr_(bgr) {}
  cv::Size size() const override { return bgr_.size(); }
  cv::Mat bgr(const cv::Rect& r) override { return bgr_(r); }

 private:
  cv::Mat bgr_;
};

struct RoadUserTrackerParams {
  TrackerParams tracker;
  bool visual = true;  // visual trackers for missed detections
  VisualTrackerParams visual_params;
  VisualTrackerKind pedestrian = VisualTrackerKind::PartitionHistogram;
  VisualTrackerKind vehicle = VisualTrackerKind::HsvTemplate;  // and cyclists
  // A detected track's model is rebuilt from its detection when it is at
  // least this many frames old (and always at birth).
  int model_refresh = 5;
  // A find overlapping a box another track got this frame by more than
  // this (IoU) is refused: two tracks on one object.
  float max_shared = 0.3f;
  // A track neither detected nor found for this many frames in a row is no
  // longer searched for (it coasts, and is matched again if detected).
  int search_misses = 5;
  // Searched frames in a row a Tentative pedestrian's visual tracker may
  // carry it over a missed detection, its hit streak kept (0: a miss
  // removes it). Why: with the detector on every second or third frame
  // (interval=auto), the min_hits detections in a row that confirm a track
  // span two or three times as many frames, and one miss among them
  // restarted the count (rendered seed 4, YOLOX every second frame: a
  // pedestrian detected on 778, 780, 784, 790 and 792 confirmed at 794, 14
  // frames after detection on every frame did). Pedestrians only: HOG's
  // windows on parts of a car come and go, and carried over their misses
  // they were confirmed as second ids of one car (real clips, HOG every
  // second frame: 14 ids for 9 cars against 12).
  int tentative_bridge = 1;
  // The flatness test (flatness.hpp) of each detected track against its
  // oldest detection of the last `flat_frames` frames, on frames with
  // pixels, an ego pose and a road (none while the car has not moved enough
  // since to tell: FlatnessParams::min_parallax). A track judged flat
  // `flat_votes` times more than upright is a window on the asphalt, no
  // road user: suppressed (MultiObjectTracker::suppress) until upright
  // verdicts outweigh the flat ones again. 0: off.
  int flat_votes = 3;
  int flat_frames = 6;
  FlatnessParams flatness;
};

struct VisualStats {
  long searches = 0, finds = 0, models = 0;
  long flat_tests = 0, flat = 0, upright = 0, flat_suppressed = 0;  // the flatness test's verdicts
};

class RoadUserTracker {
 public:
  explicit RoadUserTracker(const RoadUserTrackerParams& p = RoadUserTrackerParams());

  // One frame at time `t`: `detections` (nullptr: the detector did not run
  // on this frame), the frame's pixels (nullptr: no visual tracking), its
  // ego pose and road (either may be nullptr, see
  // MultiObjectTracker::setGeometry). Returns the tracker's report.
  const std::vector<TrackedObject>& update(double t, const std::vector<det::Detection>* detections,
                                           FrameRegions* frame, const EgoPose* ego, const GroundPlane* road);

  // For callers without pixels: the picture's size (update() takes it from
  // `frame` otherwise), see MultiObjectTracker::setFrameSize.
  void setFrameSize(cv::Size size) { tracker_.setFrameSize(size); }
  const MultiObjectTracker& tracker() const { return tracker_; }
  const VisualStats& visualStats() const { return stats_; }
  const RoadUserTrackerParams& params() const { return p_; }
  // See MultiObjectTracker::setMinHits.
  void setMinHits(int n) {
    tracker_.setMinHits(n);
    p_.tracker.min_hits = tracker_.params().min_hits;
  }
  // See MultiObjectTracker::setConfirmScore.
  void setConfirmScore(float s) {
    tracker_.setConfirmScore(s);
    p_.tracker.confirm_score = s;
  }
  void reset();

 private:
  struct Model {
    std::unique_ptr<VisualTracker> tracker;
    int age = 0;  // frames since it was built
  };
  Model& model(const Track& t);
  void buildModel(const Track& t, const cv::Rect2f& box, FrameRegions& frame);
  // The flatness test of this frame's detected tracks, and their crops
  // kept for the next.
  void testFlatness(const std::vector<det::Detection>& detections, FrameRegions& frame, const EgoPose& ego,
                    const GroundPlane& road);

  // A detected track's pixels around its detection, for the flatness test.
  struct Sighting {
    GreyCrop crop;
    cv::Rect2f box;
    EgoPose ego;
    GroundPlane road;
    long frame = -1;
  };
  // A track's last few sightings (a ring: their buffers are reused) and
  // its flat verdicts less its upright ones, at least 0.
  struct Sightings {
    std::vector<Sighting> ring;
    std::size_t next = 0;
    int votes = 0;
  };

  RoadUserTrackerParams p_;
  MultiObjectTracker tracker_;
  std::unordered_map<int, Model> models_;  // by track id
  std::unordered_map<int, Sightings> sightings_;  // by track id
  cv::Mat grey_;                           // reused
  long frames_ = 0;
  std::vector<cv::Rect2f> taken_;          // reused
  VisualStats stats_;
};

}  // namespace ppd::track
