#include "ppd/track/multi_object_tracker.hpp"

#include "ppd/detect/ground_constraint.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace ppd::track {

namespace {

bool usable(const det::Detection& d, float min_score) {
  const cv::Rect2f& b = d.box;
  return d.score >= min_score && std::isfinite(b.x) && std::isfinite(b.y) && std::isfinite(b.width) &&
         std::isfinite(b.height) && b.width > 0 && b.height > 0;
}

// The share of the smaller box's area the two boxes have in common: 1 for a
// box inside the other, however different their sizes.
float overlapOfSmaller(const cv::Rect2f& a, const cv::Rect2f& b) {
  const float smaller = std::min(a.area(), b.area());
  if (!(smaller > 0)) return 0;
  return (a & b).area() / smaller;
}

// Two vehicle boxes side by side that together make one car's box: the
// same height and bottom row, touching or overlapping across (HOG's window
// is about square, a car seen from behind and aside up to twice as wide;
// two cars in neighbouring lanes at one range are about a car's width
// apart).
// Two boxes' columns touch: less than `max_gap` of the narrower box's width
// apart across (overlapping columns are a negative gap).
bool columnsTouch(const cv::Rect2f& a, const cv::Rect2f& b, float max_gap) {
  const float gap = std::max(a.x, b.x) - std::min(a.x + a.width, b.x + b.width);
  return gap <= max_gap * std::min(a.width, b.width);
}

bool sideBySide(const cv::Rect2f& a, const cv::Rect2f& b, float max_gap) {
  const float hi = std::max(a.height, b.height), lo = std::min(a.height, b.height);
  if (!(lo > 0) || lo < 0.5f * hi) return false;
  if (std::abs((a.y + a.height) - (b.y + b.height)) > 0.35f * hi) return false;
  if (!columnsTouch(a, b, max_gap)) return false;
  return std::max(a.x + a.width, b.x + b.width) - std::min(a.x, b.x) <= 2.5f * hi;
}

}  // namespace

MultiObjectTracker::MultiObjectTracker(const TrackerParams& p) : p_(p) {}

void MultiObjectTracker::reset() {
  tracks_.clear();
  next_id_ = 1;
  started_ = false;
  searched_ = true;
  time_ = 0;
  ego_ = EgoPose();
  has_road_ = false;
  frame_ = nullptr;
  unmatched_tracks_.clear();
  removed_ids_.clear();
  report_.clear();
}

const std::vector<TrackedObject>& MultiObjectTracker::update(double t, const std::vector<det::Detection>& detections) {
  predict(t);
  associate(detections);
  return finish();
}

void MultiObjectTracker::setGeometry(const EgoPose* ego, const GroundPlane* road) {
  ego_ = ego ? *ego : EgoPose();
  has_road_ = road != nullptr;
  if (road) road_ = *road;
}

void MultiObjectTracker::predict(double t) {
  if (!std::isfinite(t)) throw std::invalid_argument("MultiObjectTracker: the timestamp is not finite");
  if (started_ && t < time_)
    throw std::invalid_argument("MultiObjectTracker: time went back from " + std::to_string(time_) + " to " +
                                std::to_string(t) + " s");
  const double dt = started_ ? t - time_ : 0;
  started_ = true;
  time_ = t;
  for (Track& tr : tracks_) {
    tr.filter.predict(dt);
    tr.motion.predict(dt);
    tr.box = tr.filter.box();
    tr.updated = false;
    tr.detection = -1;
  }
}

bool MultiObjectTracker::trackGround(const Track& t, cv::Point2d& ground) const {
  if (t.motion.initialised()) {
    const cv::Vec2d e = ego_.toEgo(t.motion.position());
    ground = {e[0], e[1]};
    return true;
  }
  ground = t.ground;
  return t.has_ground;
}

cv::Vec2d MultiObjectTracker::centreBehind(const Track& t, const cv::Vec2d& g) const {
  const double r = std::hypot(g[0], g[1]);
  if (!p_.footprint_centre || !(r > 1e-6)) return g;
  // Nominal footprints (length, width), m.
  double length = 0.3, width = 0.5;
  if (t.object_class == det::ObjectClass::Cyclist) length = 1.8, width = 0.6;
  if (t.object_class == det::ObjectClass::Vehicle) {
    length = t.vehicle_type == det::VehicleType::Bus ? 12.0 : t.vehicle_type == det::VehicleType::Truck ? 9.0 : 4.5;
    width = t.vehicle_type == det::VehicleType::Car || t.vehicle_type == det::VehicleType::None ? 1.8 : 2.5;
  }
  // The object's axis: along the road, taken as the ego car's heading. Its
  // own velocity would be better for a crossing vehicle, but while the
  // filter is young that feeds the filter's noise back into its input.
  const double heading = 0;
  const cv::Vec2d along(std::sin(heading), std::cos(heading)), across(std::cos(heading), -std::sin(heading));
  const cv::Vec2d sight = g * (1 / r);
  // The face turned to the camera is an end or a side; the centre lies half
  // the footprint behind it, away from the camera.
  const double end = sight.dot(along), side = sight.dot(across);
  if (std::abs(end) * length >= std::abs(side) * width) return g + along * (std::copysign(0.5 * length, end));
  return g + across * (std::copysign(0.5 * width, side));
}

void MultiObjectTracker::measureGround(Track& t, const det::Detection& d) {
  if (!d.has_ground) return;
  const cv::Vec2d g = centreBehind(t, {d.ground.x, d.ground.y});
  const double h = d.box.height;
  if (has_road_)
    t.motion.correct(g, {d.box.x + d.box.width / 2.0, double(d.box.y) + h}, h, road_, ego_);
  else
    t.motion.correct(g, GroundKalmanFilter::nominalCovariance(g, p_.ground.pixel_noise + p_.ground.pixel_noise_height * h),
                     ego_);
}

cv::Vec2d MultiObjectTracker::egoHeading() const { return ego_.toWorld({0, 1}) - ego_.toWorld({0, 0}); }

cv::Vec2d MultiObjectTracker::predictedPosition(const Track& t) const {
  // Undetected, a vehicle keeps to its lane: its velocity across the ego
  // car's heading comes from its last boxes, cut by the picture's edge or
  // grown past what the detector fits (the rendered overtakes: 3 m/s
  // towards our lane, which carried a passed car across the ego's path).
  if (t.object_class != det::ObjectClass::Vehicle) return t.motion.position();
  return t.motion.positionAlong(egoHeading(), time_ - t.last_seen);
}

bool MultiObjectTracker::leftPicture(const Track& t) const {
  if (t.out_of_view) return true;  // it does not come back: a new track would
  if (!(p_.coast_out_of_view > 0) || frame_size_.empty() || t.state == TrackState::Tentative ||
      !t.motion.initialised())
    return false;
  const cv::Rect2f whole(0, 0, float(frame_size_.width), float(frame_size_.height));
  if ((t.box & whole).area() < 0.5f * t.box.area()) return true;
  const cv::Vec2d ego = ego_.toEgo(predictedPosition(t));
  if (ego[1] < p_.min_forward) return true;
  // Or its road filter has carried it out: a car we pass is lost by the
  // detector once it fills much of the picture (the rendered overtakes:
  // YOLOX at 7 m, HOG at 10-12 m), and it leaves the picture at the side
  // sooner than its box's extrapolated motion says (perspective speeds it
  // up). Its footprint centre outside the frame: mostly out of sight.
  if (!has_road_) return false;
  const auto seen = road_.groundToImage({ego[0], ego[1]});
  return !seen || !whole.contains(cv::Point2f(float(seen->x), float(seen->y)));
}

double MultiObjectTracker::roadSigmas(const Track& t, const det::Detection& d, double extent) const {
  if (!d.has_ground || !t.motion.initialised()) return std::numeric_limits<double>::infinity();
  // In standard deviations of the filter's prediction and the detection's
  // road point (the filter holds footprint centres: compare like with
  // like), so that metres at 80 m, where a pixel is metres, count as
  // little as centimetres near by.
  const cv::Vec2d g(d.ground.x, d.ground.y);
  const double sigma = p_.ground.pixel_noise + p_.ground.pixel_noise_height * d.box.height;
  const cv::Point2d bottom(d.box.x + d.box.width / 2.0, double(d.box.y) + d.box.height);
  cv::Matx22d cov = has_road_ ? GroundKalmanFilter::measurementCovariance(road_, bottom, sigma)
                              : GroundKalmanFilter::nominalCovariance(g, sigma);
  cov(0, 0) += extent * extent;
  cov(1, 1) += extent * extent;
  const double m2 = t.motion.mahalanobis2(centreBehind(t, g), cov, ego_);
  return std::isfinite(m2) ? std::sqrt(m2) : std::numeric_limits<double>::infinity();
}

double MultiObjectTracker::rangeRatio(const Track& t, const det::Detection& d) const {
  cv::Point2d predicted;
  if (!d.has_ground || !t.motion.initialised() || !trackGround(t, predicted)) return 1;
  // Faces, not footprint centres, whose half length behind would shrink
  // the ratio of near ranges: the face predicted lies as far in front of
  // the predicted centre as the detection's lies in front of its own.
  const cv::Vec2d face(d.ground.x, d.ground.y), offset = centreBehind(t, face) - face;
  const double a = cv::norm(cv::Vec2d(predicted.x, predicted.y) - offset), b = cv::norm(face);
  if (!(a > 0) || !(b > 0) || !std::isfinite(a) || !std::isfinite(b)) return 1;
  return std::max(a / b, b / a);
}

double MultiObjectTracker::cost(const Track& t, const det::Detection& d) const {
  if (t.out_of_view || t.object_class != d.object_class) return std::numeric_limits<double>::infinity();
  if (p_.max_range_ratio > 0 && rangeRatio(t, d) > p_.max_range_ratio) return std::numeric_limits<double>::infinity();
  double c = 1.0 - det::intersectionOverUnion(t.box, d.box);
  if (!d.has_ground) return c;
  if (t.motion.initialised()) {
    // `ground_sigmas` standard deviations cost `ground_weight`, and no more
    // than that however far apart.
    const double m = roadSigmas(t, d);
    if (std::isfinite(m)) c += p_.ground_weight * std::min(1.0, m / p_.ground_sigmas);
    return c;
  }
  cv::Point2d g;
  if (trackGround(t, g)) c += p_.ground_weight * cv::norm(d.ground - g) / p_.ground_scale;
  return c;
}

det::VehicleType MultiObjectTracker::measuredVehicleType(const det::Detection& d) const {
  if (d.vehicle_type == det::VehicleType::Car || !has_road_ || !d.has_ground || !(d.ground.y > 0))
    return d.vehicle_type;
  // Pixels per metre across the road where the box stands; the box's height
  // in metres follows (an upright face, small pitch).
  const auto a = road_.groundToImage({d.ground.x - 0.5, d.ground.y});
  const auto b = road_.groundToImage({d.ground.x + 0.5, d.ground.y});
  if (!a || !b) return d.vehicle_type;
  const double per_metre = cv::norm(*b - *a);
  if (!(per_metre > 0)) return d.vehicle_type;
  return d.box.height / per_metre < p_.max_car_height ? det::VehicleType::Car : d.vehicle_type;
}

bool MultiObjectTracker::confirmable(const Track& t) const {
  if (t.hit_streak < p_.min_hits) return false;
  if (!(p_.confirm_score > 0) || t.object_class != det::ObjectClass::Vehicle) return true;
  const float s = std::clamp(p_.confirm_score, 1e-6f, 1 - 1e-6f);
  return t.streak_evidence >= float(p_.min_hits) * std::log(s / (1 - s));
}

void MultiObjectTracker::count(Track& t, const det::Detection& d, int index) {
  t.box = t.filter.box();
  t.updated = true;
  t.detection = index;
  t.score = d.score;
  if (t.hits++ == 0) t.first_seen = time_;
  t.last_seen = time_;
  t.hit_streak++;
  const float score = std::clamp(d.score, 1e-6f, 1 - 1e-6f);
  t.streak_evidence += std::min(std::log(score / (1 - score)), kMaxHitEvidence);
  t.misses = 0;
  t.undetected = 0;
  t.missed_searches = 0;
  if (d.has_ground) {
    t.has_ground = true;
    t.ground = d.ground;
  }
  if (d.object_class == det::ObjectClass::Vehicle && d.vehicle_type != det::VehicleType::None) {
    t.type_votes[int(measuredVehicleType(d))] += std::max(d.score, 1e-3f);
    int best = int(d.vehicle_type);
    for (int k = 1; k < 4; k++)
      if (t.type_votes[k] > t.type_votes[best]) best = k;
    t.vehicle_type = det::VehicleType(best);
  }
  measureGround(t, d);
  if (t.state == TrackState::Lost) t.state = TrackState::Confirmed;
}

void MultiObjectTracker::skipDetection() {
  frame_ = nullptr;
  searched_ = false;
  usable_.clear();
  unmatched_tracks_.clear();
  for (int i = 0; i < static_cast<int>(tracks_.size()); i++) unmatched_tracks_.push_back(i);
}

void MultiObjectTracker::associate(const std::vector<det::Detection>& detections) {
  frame_ = &detections;
  searched_ = true;
  usable_.clear();
  for (int i = 0; i < static_cast<int>(detections.size()); i++)
    if (usable(detections[i], p_.min_score)) usable_.push_back(i);
  detection_used_.assign(detections.size(), 0);

  const int nt = static_cast<int>(tracks_.size()), nd = static_cast<int>(usable_.size());
  cost_.assign(nt, nd);
  for (int i = 0; i < nt; i++)
    for (int j = 0; j < nd; j++) cost_(i, j) = cost(tracks_[i], detections[usable_[j]]);
  assigner_.solve(p_.method, cost_, 1.0 - p_.min_iou, assignment_);

  unmatched_tracks_.clear();
  for (int i = 0; i < nt; i++) {
    const int j = assignment_.col_of_row[i];
    if (j < 0) {
      unmatched_tracks_.push_back(i);
      continue;
    }
    tracks_[i].filter.correct(detections[usable_[j]].box);
    count(tracks_[i], detections[usable_[j]], usable_[j]);
    detection_used_[usable_[j]] = 1;
  }
  if (p_.reacquire_sigmas > 0) reacquire(detections);
}

void MultiObjectTracker::reacquire(const std::vector<det::Detection>& detections) {
  road_pairs_.clear();
  for (int i : unmatched_tracks_) {
    const Track& t = tracks_[i];
    if (t.state == TrackState::Tentative || t.out_of_view) continue;
    // A track detected on most frames since it started is a car: its road
    // filter is trusted to find it again by whatever part of it HOG boxes,
    // whose road point can be a car's width off the filter's
    // (udacity-project-small2: the white sedan in the next lane, unboxed
    // for 0.4 s while the visual tracker slid its box off towards the
    // frame's edge, was boxed again by its left part about a metre from the
    // filter's position, 7-9 standard deviations 16 m ahead, and came back
    // under a new id twice).
    const bool established = t.searched >= 2 * p_.min_hits && p_.reacquire_established_ratio > 0 &&
                             float(t.hits) >= p_.reacquire_established_ratio * float(t.searched);
    for (int j : usable_) {
      if (detection_used_[j] || detections[j].object_class != t.object_class) continue;
      // A part of the car at its range has about the track's box height
      // (HOG's window is about square: halves and whole car alike); a
      // box of another size there is something else (on the rendered
      // drive, HOG's false tracks on the scenery took 8 more boxes
      // without this).
      // ... and lies in the car's columns or beside them: a road filter
      // that misread a car's growing box as closing fast predicts it metres
      // aside, where HOG's false boxes on the asphalt's shadows are
      // (test_video: the white car's track, lost for a frame, took a box
      // on the empty lane 450 px to the left and made a cut-in of it).
      const float height_ratio = detections[j].box.height / std::max(1.0f, t.box.height);
      const bool wide = established && height_ratio >= 0.6f && height_ratio <= 1.6f &&
                        columnsTouch(t.box, detections[j].box, p_.part_gap);
      if (p_.max_range_ratio > 0 && rangeRatio(t, detections[j]) > p_.max_range_ratio) continue;
      const double m = roadSigmas(t, detections[j], wide ? p_.part_road_extent : 0);
      if (m <= p_.reacquire_sigmas) road_pairs_.push_back({m, i, j});
    }
  }
  if (road_pairs_.empty()) return;
  std::sort(road_pairs_.begin(), road_pairs_.end(),
            [](const RoadPair& a, const RoadPair& b) { return a.sigmas < b.sigmas; });
  for (const RoadPair& rp : road_pairs_) {
    Track& t = tracks_[rp.track];
    if (t.updated || detection_used_[rp.detection]) continue;
    const det::Detection& d = detections[rp.detection];
    t.filter = BoxFilter(d.box, p_.filter);  // its prediction had drifted off
    count(t, d, rp.detection);
    detection_used_[rp.detection] = 1;
  }
  unmatched_tracks_.erase(std::remove_if(unmatched_tracks_.begin(), unmatched_tracks_.end(),
                                         [this](int i) { return tracks_[i].updated; }),
                          unmatched_tracks_.end());
}

void MultiObjectTracker::suppress(int index, bool suppressed) {
  if (index < 0 || index >= static_cast<int>(tracks_.size()))
    throw std::out_of_range("MultiObjectTracker::suppress: no track " + std::to_string(index));
  tracks_[index].suppressed = suppressed;
}

void MultiObjectTracker::correct(int index, const cv::Rect2f& box) {
  if (index < 0 || index >= static_cast<int>(tracks_.size()))
    throw std::out_of_range("MultiObjectTracker::correct: no track " + std::to_string(index));
  Track& t = tracks_[index];
  if (t.out_of_view) return;
  t.filter.correct(box);
  t.box = t.filter.box();
  t.updated = true;
  t.misses = 0;
  if (t.state == TrackState::Lost) t.state = TrackState::Confirmed;
  // A box cut by the frame's bottom has no road point (its bottom row is
  // farther than the object: det::GroundConstraint::groundPoint).
  const bool cut_below = !frame_size_.empty() && det::cutByFrameBottom(box, frame_size_);
  if (has_road_ && !cut_below) {
    const cv::Point2d bottom(box.x + box.width / 2.0, double(box.y) + box.height);
    if (const auto g = road_.imageToGround(bottom))
      t.motion.correct(centreBehind(t, {g->x, g->y}), bottom, box.height, road_, ego_);
  }
}

bool MultiObjectTracker::apartOnRoad(const Track& a, const Track& b) const {
  if (!(p_.part_road_sigmas > 0) || overlapOfSmaller(a.box, b.box) >= p_.part_min_overlap ||
      !a.motion.initialised() || !b.motion.initialised())
    return false;
  // Both filters' uncertainty, and the spread of one car's parts.
  const cv::Vec2d d = a.motion.position() - b.motion.position();
  const cv::Matx44d &pa = a.motion.covariance(), &pb = b.motion.covariance();
  const double e2 = p_.part_road_extent * p_.part_road_extent;
  const cv::Matx22d S(pa(0, 0) + pb(0, 0) + e2, pa(0, 1) + pb(0, 1), pa(1, 0) + pb(1, 0), pa(1, 1) + pb(1, 1) + e2);
  const double m2 = (d.t() * S.inv() * d)(0);
  return std::isfinite(m2) && m2 > p_.part_road_sigmas * p_.part_road_sigmas;
}

bool MultiObjectTracker::apartOnRoad(const Track& t, const det::Detection& d) const {
  if (!(p_.part_road_sigmas > 0) || overlapOfSmaller(t.box, d.box) >= p_.part_min_overlap) return false;
  return roadSigmas(t, d, p_.part_road_extent) > p_.part_road_sigmas;
}

bool MultiObjectTracker::partAside(const cv::Rect2f& whole, const cv::Rect2f& part) const {
  if (!(p_.part_aside_height > 0) || !has_road_ || !(part.height < whole.height)) return false;
  if (!columnsTouch(whole, part, p_.part_gap)) return false;
  const float part_bottom = part.y + part.height, whole_bottom = whole.y + whole.height;
  if (part_bottom < whole.y + 0.5f * whole.height || part_bottom > whole_bottom + 0.05f * whole.height) return false;
  const auto gw = road_.imageToGround({whole.x + whole.width / 2.0, double(whole_bottom)});
  const auto gp = road_.imageToGround({part.x + part.width / 2.0, double(part_bottom)});
  if (!gw || !gp || !(gw->y > 0) || !(gp->y > 0)) return false;
  if (std::abs(gp->x - gw->x) > p_.part_aside_lateral) return false;
  // Heights in metres go as pixels times range (the same camera).
  return double(part.height) * gp->y < p_.part_aside_height * double(whole.height) * gw->y;
}

bool MultiObjectTracker::inPicture(const Track& t) const {
  if (t.out_of_view || t.state == TrackState::Removed || !(t.box.area() > 0)) return false;
  if (frame_size_.empty()) return true;
  const cv::Rect2f whole(0, 0, float(frame_size_.width), float(frame_size_.height));
  return (t.box & whole).area() >= 0.5f * t.box.area();
}

void MultiObjectTracker::markDuplicates() {
  const int n = static_cast<int>(tracks_.size());
  for (int i = 0; i < n; i++) {
    Track& a = tracks_[i];
    bool shared = false;
    if (p_.duplicate_overlap > 0 && a.object_class == det::ObjectClass::Vehicle && inPicture(a)) {
      for (int j = 0; j < n && !shared; j++) {
        const Track& b = tracks_[j];
        if (j == i || b.object_class != a.object_class || !inPicture(b) || b.suppressed) continue;
        // The flank of b's car, however small beside it and however often
        // detected: the car's rear, once confirmed, holds the object.
        if (b.state == TrackState::Confirmed && partAside(b.box, a.box)) {
          shared = true;
          continue;
        }
        // The one detected more often keeps the object (the older on a tie).
        if (b.hits < a.hits || (b.hits == a.hits && b.id > a.id)) continue;
        const float small = std::min(a.box.area(), b.box.area()), large = std::max(a.box.area(), b.box.area());
        if (small < p_.duplicate_area_ratio * large) continue;
        shared = overlapOfSmaller(a.box, b.box) >= p_.duplicate_overlap ||
                 (sideBySide(a.box, b.box, p_.part_gap) && !apartOnRoad(a, b));
      }
    }
    a.shared = shared ? a.shared + 1 : 0;
    if (a.shared > p_.duplicate_frames) a.state = TrackState::Removed;
  }
}

void MultiObjectTracker::startTracks() {
  births_.clear();
  for (int i : usable_)
    if (!detection_used_[i] && (*frame_)[i].score >= p_.birth_score) births_.push_back(i);
  // Best first, ties in detection order (births_ is ascending): the order a
  // stable sort gives, without its temporary buffer, which GCC 12's
  // libstdc++ frees in a way AddressSanitizer reports as a mismatch.
  std::sort(births_.begin(), births_.end(), [this](int a, int b) {
    const double sa = (*frame_)[a].score, sb = (*frame_)[b].score;
    return sa > sb || (sa == sb && a < b);
  });
  const std::size_t before = tracks_.size();
  for (int i : births_) {
    const det::Detection& d = (*frame_)[i];
    // On an object a track has this frame (detected or found), or one a
    // better detection has just started: a part of it, or a box around it.
    bool taken = false;
    if (p_.birth_overlap > 0 && d.object_class == det::ObjectClass::Vehicle)
      for (std::size_t k = 0; k < tracks_.size() && !taken; k++) {
        const Track& t = tracks_[k];
        if (t.object_class != d.object_class || t.state == TrackState::Removed || t.out_of_view) continue;
        if (k < before && !t.updated) continue;  // a prediction alone holds no object
        taken = overlapOfSmaller(t.box, d.box) >= p_.birth_overlap ||
                (sideBySide(t.box, d.box, p_.part_gap) && !apartOnRoad(t, d)) || partAside(t.box, d.box);
      }
    if (taken) continue;
    Track t;
    t.id = next_id_++;
    t.object_class = d.object_class;
    t.filter = BoxFilter(d.box, p_.filter);
    t.motion = GroundKalmanFilter(p_.ground);
    t.age = 1;
    t.searched = 1;
    count(t, d, i);
    if (confirmable(t)) t.state = TrackState::Confirmed;  // min_hits 1: at once
    tracks_.push_back(t);
  }
}

const std::vector<TrackedObject>& MultiObjectTracker::finish() {
  for (Track& t : tracks_) {
    t.age++;
    if (searched_) t.searched++;
    if (t.detection < 0) t.undetected++;
    if (searched_ && t.detection < 0) t.missed_searches++;
    if (!t.updated && leftPicture(t)) {
      // Out of sight, not lost: its road filter goes on alone for a while,
      // a vehicle in its lane (predictedPosition).
      if (!t.out_of_view && t.object_class == det::ObjectClass::Vehicle)
        t.motion.keepAlong(egoHeading(), time_ - t.last_seen);
      t.out_of_view = true;
      t.state = time_ - t.last_seen > p_.coast_out_of_view ? TrackState::Removed : TrackState::Lost;
      t.misses++;
      t.hit_streak = 0;
      t.streak_evidence = 0;
      continue;
    }
    if (t.undetected > p_.max_undetected) {
      t.state = TrackState::Removed;
      continue;
    }
    // Undetected again on a searched frame, with too little evidence of an
    // object behind it: detected on too few of the frames searched.
    // Vehicles only: pedestrians walk in groups and hide one another for up
    // to a second (TUD-Campus: 65.5 % MOTA without the rule, 63.5 % with it).
    if (searched_ && t.detection < 0 && p_.min_hit_ratio > 0 && t.object_class == det::ObjectClass::Vehicle &&
        t.searched >= 2 * p_.min_hits &&
        float(t.hits) < p_.min_hit_ratio * float(t.searched)) {
      t.state = TrackState::Removed;
      continue;
    }
    if (t.updated) continue;
    // A frame nobody searched is no evidence against a track that was not lost.
    if (!searched_ && t.state != TrackState::Lost) continue;
    t.misses++;
    t.hit_streak = 0;
    t.streak_evidence = 0;
    if (t.state == TrackState::Tentative) t.state = TrackState::Removed;
    else if (t.misses > p_.max_age) t.state = TrackState::Removed;
    else t.state = TrackState::Lost;
  }

  markDuplicates();
  // Confirmed by `min_hits` detections in a row, unless on an object another
  // track has: judged on this frame's boxes, so that a track does not get
  // confirmed (and its id counted) on the very frame its box grows onto a
  // car another track has (solidWhiteRight: a whole-car window beside the
  // track on the grey sedan's half, confirmed, then removed 3 frames on).
  for (Track& t : tracks_)
    if (t.state == TrackState::Tentative && t.detection >= 0 && confirmable(t) && t.shared == 0 && !t.suppressed)
      t.state = TrackState::Confirmed;
  if (frame_) startTracks();
  frame_ = nullptr;
  searched_ = true;

  removed_ids_.clear();
  std::size_t kept = 0;
  for (std::size_t k = 0; k < tracks_.size(); k++) {
    if (tracks_[k].state == TrackState::Removed) {
      removed_ids_.push_back(tracks_[k].id);
      continue;
    }
    if (kept != k) tracks_[kept] = tracks_[k];
    kept++;
  }
  tracks_.resize(kept);

  report_.clear();
  for (const Track& t : tracks_) {
    const bool shown = !t.suppressed && (t.state == TrackState::Confirmed || t.out_of_view ||
                                         (t.state == TrackState::Lost && t.misses <= p_.report_lost));
    if (!shown) continue;
    TrackedObject o;
    o.id = t.id;
    o.box = t.out_of_view ? cv::Rect2f() : t.box;
    o.out_of_view = t.out_of_view;
    o.object_class = t.object_class;
    o.vehicle_type = t.vehicle_type;
    o.state = t.state;
    o.predicted = !t.updated;
    o.visual = t.updated && t.detection < 0;
    o.score = t.score;
    o.age = t.age;
    o.misses = t.misses;
    o.undetected = t.undetected;
    o.first_seen = t.first_seen;
    o.last_seen = t.last_seen;
    o.has_ground = t.has_ground;
    o.ground = t.ground;
    o.has_motion = t.motion.initialised();
    if (o.has_motion) o.motion = t.motion.state(ego_);
    o.detection = t.detection;
    report_.push_back(o);
  }
  return report_;
}

}  // namespace ppd::track
