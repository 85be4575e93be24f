// The tracking component (paper section 6): one hypothesis per road user,
// detections of each frame matched to the hypotheses' predicted boxes
// greedily, best pair first (or optimally, as an option), new hypotheses
// from the unmatched detections.
//
// Life cycle: a track is Tentative until `min_hits` detections in a row,
// then Confirmed; a Tentative track missed once is removed (most are false
// alarms). A Confirmed track without a detection is Lost: it coasts on its
// prediction and may be matched again, keeping its id, until it has been
// missed more than `max_age` frames in a row; then it is Removed.
//
// Association cost of a track and a detection of the same class:
//   (1 - IoU(predicted box, detection box)) + ground_weight * min(1, m / ground_sigmas)
// where m is the Mahalanobis distance of the detection's road point from the
// track's ground filter (d / ground_scale, d in metres from its last road
// point, before the filter has a state), when both have one. A pair matches only if its cost is
// at most 1 - min_iou: the road distance eats into the overlap a pair
// needs. Classes never mix. The optimal (Hungarian) matching maximises the
// sum of (1 - min_iou - cost) over its pairs.
//
// Range gate: a detection whose road point is much farther or nearer than
// the track's prediction is another thing, however well the boxes overlap
// (TrackerParams::max_range_ratio).
//
// Re-acquisition: a confirmed track the overlap gate left without a
// detection gets a second chance on the road alone. Its box prediction
// drifts within a few frames when its object moves fast in the picture (a
// car passing close by shrinks and slides across it), but its road filter,
// in metres, still predicts well; an unmatched detection of its class
// within `reacquire_sigmas` standard deviations of that prediction
// continues the track, nearest pair first, with the box filter started
// again from the detection, instead of starting a new track under a new id.
//
// Road positions: with setGeometry() (the frame's ego pose and ground
// homography) every track has a GroundKalmanFilter in the drive frame, fed
// with its detections' road points and its visual measurements' box
// bottoms; the association compares a detection's road point with the
// filter's prediction moved into the current ego frame (trackGround()).
// Without geometry the ego pose is the identity (the ego frame is taken for
// the world) and only detections' own road points feed the filter.
// Between associate() (or skipDetection() on a frame the detector did not
// search) and finish() the caller may measure the tracks left without a
// detection itself (a visual tracker) and correct() them.
#pragma once

#include "ppd/detect/detection.hpp"
#include "ppd/track/assignment.hpp"
#include "ppd/track/box_filter.hpp"
#include "ppd/track/ground_ekf.hpp"

#include <vector>

namespace ppd::track {

// Values as PpdTrackState in the metadata library; Removed is never reported.
enum class TrackState { Tentative = 0, Confirmed = 1, Lost = 2, Removed = 3 };

struct TrackerParams {
  AssignmentMethod method = AssignmentMethod::Greedy;
  int min_hits = 3;            // detections in a row that confirm a track
  // ... and scores strong enough (issue 24, real footage): the run of hits
  // must also sum to min_hits times the log-odds of `confirm_score`, each
  // detection's log-odds capped at kMaxHitEvidence. min_hits detections
  // scoring confirm_score confirm, as do more of weaker ones. A detector's
  // false alarms on scenery (HOG on barriers, trees, the road) come back
  // frame after frame but with weak scores (solidWhiteRight and the udacity
  // clips: a median 0.65-0.92 against 0.96-0.997 for the cars); counting
  // hits alone confirmed them. For scores that are probabilities (HOG's
  // logistic of its margin). Vehicles only: the people detector scores a
  // walking pedestrian lower (a rendered drive's pedestrian MOTA fell from
  // 0.18 to 0.01 with it). 0: off.
  float confirm_score = 0;
  int max_age = 30;            // frames in a row a confirmed track may go undetected before removal
  float min_iou = 0.3f;        // association gate: the least overlap with the predicted box
  float min_score = 0;         // detections scoring less are ignored
  // A track starts only from a detection scoring at least this. In the
  // detector's own score scale: 0.85 suits the Faster R-CNN scores of the
  // MOTChallenge detections (docs/tracking.md); set it per detector.
  float birth_score = 0.85f;
  // The road term of the association cost: `ground_weight` for a detection
  // `ground_sigmas` standard deviations from the track's ground filter
  // (capped there), or, before the filter has a state, for `ground_scale`
  // metres from the track's last road point.
  double ground_weight = 0.2;
  double ground_sigmas = 10.0;
  double ground_scale = 2.0;   // m
  // The re-acquisition gate (see above), in standard deviations of the
  // filter's prediction and the detection's road point; 0: off. 3.0 keeps
  // 99 % of true pairs (two degrees of freedom).
  double reacquire_sigmas = 3.0;
  // A track detected on at least this share of the frames searched since it
  // started (and 2 x min_hits of them) is re-acquired with the road gate
  // widened by `part_road_extent` (a part of the car boxed instead of the
  // whole) by a box of about its box's height (0.6-1.6 times) whose columns
  // touch its box's (within `part_gap`, below); 0: never.
  float reacquire_established_ratio = 0.7f;
  int report_lost = 2;         // frames a Lost track is still reported, at its predicted box
  // Seconds a confirmed track that has left the picture (its predicted box
  // mostly outside the frame, or its road position beside or behind the
  // camera) is still reported from its road filter alone, with an empty
  // box: a car being overtaken passes beside the ego car and behind it out
  // of sight, and the events need where it went. 0: never. Needs the
  // frame's size (setFrameSize) and a road filter with a state.
  double coast_out_of_view = 2.5;
  double min_forward = 1.5;    // m: closer than this ahead the camera cannot see the road
  // Frames a track may go without a detection at all, visual measurements
  // or not, before removal (a visual tracker alone would hold on forever).
  int max_undetected = 30;
  // A box's bottom centre is the nearest face of the object, not its
  // centre: road points are moved away from the camera by the half extent
  // of a nominal footprint along the line of sight (true: the filter tracks
  // footprint centres; false: the faces seen).
  bool footprint_centre = true;
  // A vehicle whose box is less than this many metres tall where it stands
  // counts as a car whatever the detector called it: COCO detectors call a
  // near car a truck, and a truck's footprint puts its centre 2 m too far.
  double max_car_height = 2.4;
  // One track per object (issue 24: real footage). HOG's window has a fixed
  // shape, so a car wider than it draws several partial boxes side by side,
  // and a window a scale up holds the whole car and some road: each of them
  // started a track of its own on the same car. An unmatched detection that
  // has at least `birth_overlap` of the smaller box's area in common with a
  // track in the picture (or with a detection that started a track this
  // frame, best scores first) starts none. Vehicles only: pedestrians walk
  // in groups, one half behind another (TUD-Campus). 0: off.
  float birth_overlap = 0.6f;
  // The same for a vehicle box beside a vehicle track's, of its height and
  // on its bottom row, less than `part_gap` of the narrower box's width
  // apart across (negative: overlapping), the two together no wider than
  // 2.5 heights: the other half of the car. It also counts as a duplicate
  // (below). Only with birth_overlap > 0 (births) or duplicate_overlap > 0.
  float part_gap = 0.15f;
  // ... unless the road says two cars: a car in the next lane a few metres
  // farther on draws a box of about the same height on about the same row,
  // touching a track's (solidWhiteRight: the grey sedan beside the red SUV
  // 6 m farther on was removed as the SUV's other half three times). Two
  // boxes sharing less than `part_min_overlap` of the smaller whose road
  // filters (or a filter and a detection's road point) are more than
  // `part_road_sigmas` standard deviations apart, `part_road_extent` metres
  // allowed besides for the spread of one car's parts, are two objects.
  // 0: off.
  double part_road_sigmas = 3.5;
  double part_road_extent = 1.0;  // m
  float part_min_overlap = 0.3f;
  // A car seen aside draws a HOG window on its flank as well: beside the
  // box of its rear, within its rows, the bottom on the far wheel
  // (test_video: the white car's rear 130 px tall, its flank 56-65 px,
  // 15-40 px of their columns shared, a track of its own for the whole
  // clip). A vehicle box touching a vehicle track's across, its bottom in
  // the lower half of the track's rows, its road point within
  // `part_aside_lateral` metres of the track's across, and less than
  // `part_aside_height` times as tall in metres where it stands (a whole
  // car farther on, as tall as the near one, is another car) is part of
  // the track's car: it starts no track, and a track on it is a duplicate.
  // With road points only; 0: off.
  double part_aside_height = 0.7;
  double part_aside_lateral = 1.5;  // m
  // Two tracks on one object (vehicles): a track whose box shares at least
  // `duplicate_overlap` of the smaller box's area with a track detected more
  // often, boxes of comparable size (the smaller at least
  // `duplicate_area_ratio` of the larger: a far car seen past a near one is
  // another object), for more than `duplicate_frames` frames in a row is
  // removed, and a tentative one is not confirmed while it does. 0: off.
  float duplicate_overlap = 0.7f;
  float duplicate_area_ratio = 0.25f;
  int duplicate_frames = 3;
  // Evidence: a track detected on less than `min_hit_ratio` of the frames
  // the detector searched since it started (counted once it is
  // 2 x min_hits such frames old) is removed when it goes undetected again.
  // Real cars are detected on most frames; a false alarm of a detector's
  // is confirmed by a lucky run of hits, then lived on for a second on
  // sporadic hits and visual finds (HOG on trees and barriers). Vehicles
  // only (pedestrians in a group hide one another for long). 0: off.
  float min_hit_ratio = 0.5f;
  // One object does not jump along the line of sight (issue 24, KITTI 00).
  // HOG windows at other scale steps frame the road from the vanishing
  // point down, or the next parked car farther on, and overlap a track's
  // box enough to match while their road points are 20-100 % farther or
  // nearer than the track's in the next frame: the road term, in standard
  // deviations, lets that pass 15-25 m ahead, where a bottom row's 4 %
  // noise is metres (and it is capped in the cost). A detection whose face
  // is more than `max_range_ratio` times farther or nearer than the face
  // the track's road filter predicts neither continues nor re-acquires
  // it. With road points only; 0: off.
  double max_range_ratio = 1.5;
  BoxFilterParams filter;
  GroundFilterParams ground;
};

struct Track {
  int id = 0;
  det::ObjectClass object_class = det::ObjectClass::None;
  // The type most detections said (scores summed per type): detectors
  // flip between car, bus and truck as a vehicle comes near, and the type
  // sets the footprint the road point is moved by.
  det::VehicleType vehicle_type = det::VehicleType::None;
  float type_votes[4] = {0, 0, 0, 0};  // per det::VehicleType
  TrackState state = TrackState::Tentative;
  int hits = 0;        // frames with a detection
  int hit_streak = 0;  // of those, in a row up to now
  float streak_evidence = 0;  // the log-odds of the scores of the hit streak, summed
  int age = 0;         // frames since the track started
  int misses = 0;      // frames in a row without a detection
  float score = 0;     // of the last detection
  double first_seen = 0, last_seen = 0;  // s: times of the first and the latest detection
  int undetected = 0;  // frames in a row without a detection (visual measurements do not count)
  int searched = 0;    // frames the detector searched since the track started (the first included)
  int missed_searches = 0;  // of those, the latest in a row without a detection
  int shared = 0;      // frames in a row its box has been on a track detected more often (a duplicate)
  bool has_ground = false;
  cv::Point2d ground;  // last measured road position (ego frame of that frame, metres)
  BoxFilter filter;
  GroundKalmanFilter motion;  // road position and velocity, drive frame
  cv::Rect2f box;        // this frame: the corrected box, or the prediction
  bool updated = false;  // measured this frame
  int detection = -1;    // index (in the frame's input) of the detection it got, or -1
  bool out_of_view = false;  // has left the picture: coasting on its road filter
  bool suppressed = false;   // no road user (see suppress())
};

// What the tracker reports for one track in one frame.
struct TrackedObject {
  int id = 0;
  cv::Rect2f box;
  det::ObjectClass object_class = det::ObjectClass::None;
  det::VehicleType vehicle_type = det::VehicleType::None;
  TrackState state = TrackState::Confirmed;
  bool predicted = false;  // no measurement this frame: the box is the prediction
  bool out_of_view = false;  // out of the picture: empty box, road state predicted
  bool visual = false;     // measured this frame by a visual tracker, not a detection
  float score = 0;
  int age = 0, misses = 0;
  int undetected = 0;  // frames in a row without a detection
  double first_seen = 0, last_seen = 0;
  bool has_ground = false;
  cv::Point2d ground;  // last measured road position
  bool has_motion = false;  // `motion` holds the road filter's state
  GroundState motion;
  int detection = -1;  // index of this frame's detection, or -1
};

class MultiObjectTracker {
 public:
  explicit MultiObjectTracker(const TrackerParams& p = TrackerParams());

  // One frame at time `t` (seconds, increasing): the phases below in order.
  // Returns the Confirmed tracks (and Lost ones within `report_lost`).
  const std::vector<TrackedObject>& update(double t, const std::vector<det::Detection>& detections);

  // The ego pose and road of the next frames (until set again); nullptr
  // for either: none (identity pose; no road, so visual measurements give
  // no road positions). Call before predict().
  void setGeometry(const EgoPose* ego, const GroundPlane* road);
  // The picture's size, for telling tracks that left it (see
  // TrackerParams::coast_out_of_view); empty (the default): unknown.
  void setFrameSize(cv::Size size) { frame_size_ = size; }
  // Moves every track to time `t`. std::invalid_argument if `t` is not
  // finite or earlier than the previous frame's.
  void predict(double t);
  // Matches the frame's detections to the tracks and corrects the matched
  // ones. Detections with an empty or non-finite box, or a score below
  // `min_score` (or NaN), are ignored. `detections` must outlive finish().
  void associate(const std::vector<det::Detection>& detections);
  // Instead of associate() on a frame the detector did not search: every
  // track is unmatched, and finish() does not count the frame as a miss
  // for tracks still Tentative or Confirmed (a Lost one ages on).
  void skipDetection();
  // Indices into tracks() of those that got no detection in associate().
  const std::vector<int>& unmatchedTracks() const { return unmatched_tracks_; }
  // A measurement of track `index` from elsewhere (a visual tracker): it
  // keeps the track alive like a detection but does not count towards
  // confirming it.
  void correct(int index, const cv::Rect2f& box);
  // Track `index` is no road user (the caller looked at its pixels: a
  // patch of road), or is one again: a suppressed track goes on taking the
  // detections on its thing, so that they start no new track, but is
  // neither confirmed nor reported, nor the one a duplicate gives way to.
  void suppress(int index, bool suppressed);
  // Ages the unmatched tracks, starts tracks from unmatched detections,
  // drops the removed ones and returns the report of the frame.
  const std::vector<TrackedObject>& finish();

  const std::vector<Track>& tracks() const { return tracks_; }
  // Ids of the tracks removed by the last finish().
  const std::vector<int>& removedIds() const { return removed_ids_; }
  const TrackerParams& params() const { return p_; }
  // Detections in a row that confirm a track from now on (at least 1);
  // tracks already confirmed stay so.
  void setMinHits(int n) { p_.min_hits = n < 1 ? 1 : n; }
  // TrackerParams::confirm_score from now on (0: off).
  void setConfirmScore(float s) { p_.confirm_score = s; }
  // The most log-odds one detection adds to TrackerParams::confirm_score's
  // sum (a score of 0.99): one lucky window does not confirm a track alone.
  static constexpr float kMaxHitEvidence = 4.6f;
  void reset();

 private:
  // Where the track is expected on the road in this frame's ego frame: its
  // filter's prediction, else its last measurement.
  bool trackGround(const Track& t, cv::Point2d& ground) const;
  void measureGround(Track& t, const det::Detection& d);
  // Hit streak and its scores enough to confirm (min_hits, confirm_score).
  bool confirmable(const Track& t) const;
  // The footprint centre behind the face seen at `g` (ego frame).
  cv::Vec2d centreBehind(const Track& t, const cv::Vec2d& g) const;
  double cost(const Track& t, const det::Detection& d) const;
  // Standard deviations between `t`'s road filter and `d`'s road point
  // (infinite without both); `extent`: metres of spread allowed besides.
  double roadSigmas(const Track& t, const det::Detection& d, double extent = 0) const;
  // How many times farther or nearer `d`'s face is than the one `t`'s road
  // filter predicts (>= 1; 1 without both).
  double rangeRatio(const Track& t, const det::Detection& d) const;
  // The two boxes side by side are two objects on the road
  // (TrackerParams::part_road_sigmas).
  bool apartOnRoad(const Track& a, const Track& b) const;
  bool apartOnRoad(const Track& t, const det::Detection& d) const;
  // Whether `part` is a window on the flank of the car whose box is `whole`
  // (TrackerParams::part_aside_height).
  bool partAside(const cv::Rect2f& whole, const cv::Rect2f& part) const;
  // The second, road-only chance of the unmatched confirmed tracks.
  void reacquire(const std::vector<det::Detection>& detections);
  // `t` (not measured this frame) has left the picture.
  bool leftPicture(const Track& t) const;
  cv::Vec2d egoHeading() const;  // drive frame, unit length
  cv::Vec2d predictedPosition(const Track& t) const;  // its road filter's, drive frame
  // The detection's vehicle type, corrected by its height on the road.
  det::VehicleType measuredVehicleType(const det::Detection& d) const;
  // The bookkeeping of a detection given to `t` (its filter already has it).
  void count(Track& t, const det::Detection& d, int index);
  // `t` is in the picture and its box can be compared with others.
  bool inPicture(const Track& t) const;
  // Counts, for every track, the frames it has shared its object with a
  // track detected more often (Track::shared).
  void markDuplicates();
  // Starts tracks from the unmatched detections, best first, but none on
  // an object a track (or an earlier birth) already has.
  void startTracks();

  TrackerParams p_;
  std::vector<Track> tracks_;
  int next_id_ = 1;
  bool started_ = false;
  bool searched_ = true;  // this frame had detections (associate), not skipDetection()
  double time_ = 0;
  EgoPose ego_;
  bool has_road_ = false;
  GroundPlane road_;
  cv::Size frame_size_;
  const std::vector<det::Detection>* frame_ = nullptr;  // the detections of associate(), until finish()
  // Reused frame after frame.
  std::vector<int> usable_;  // indices of the detections taken into account
  std::vector<char> detection_used_;
  std::vector<int> unmatched_tracks_, removed_ids_;
  std::vector<TrackedObject> report_;
  struct RoadPair {
    double sigmas;
    int track, detection;
  };
  std::vector<RoadPair> road_pairs_;
  std::vector<int> births_;  // detections in the order they may start tracks
  CostMatrix cost_;
  Assignment assignment_;
  Assigner assigner_;
};

}  // namespace ppd::track
