#include "ppd/track/road_user_tracker.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>

namespace ppd::track {

void FrameRegions::grey(const cv::Rect& r, cv::Mat& out) { cv::cvtColor(bgr(r), out, cv::COLOR_BGR2GRAY); }

RoadUserTracker::RoadUserTracker(const RoadUserTrackerParams& p) : p_(p), tracker_(p.tracker) {}

void RoadUserTracker::reset() {
  tracker_.reset();
  models_.clear();
  sightings_.clear();
  stats_ = VisualStats();
}

RoadUserTracker::Model& RoadUserTracker::model(const Track& t) {
  auto it = models_.find(t.id);
  if (it == models_.end()) {
    const VisualTrackerKind kind = t.object_class == det::ObjectClass::Pedestrian ? p_.pedestrian : p_.vehicle;
    it = models_.emplace(t.id, Model{makeVisualTracker(kind, p_.visual_params), 0}).first;
  }
  return it->second;
}

void RoadUserTracker::buildModel(const Track& t, const cv::Rect2f& box, FrameRegions& frame) {
  Model& m = model(t);
  if (m.tracker->ready() && m.age < p_.model_refresh) return;
  const cv::Rect r = m.tracker->region(box, frame.size());
  if (r.empty()) return;
  if (m.tracker->init(frame.bgr(r), r.tl(), box)) {
    stats_.models++;
    m.age = 0;
  }
}

void RoadUserTracker::testFlatness(const std::vector<det::Detection>& detections, FrameRegions& frame,
                                   const EgoPose& ego, const GroundPlane& road) {
  const std::vector<Track>& tracks = tracker_.tracks();
  const cv::Rect whole(cv::Point(), frame.size());
  for (int i = 0; i < static_cast<int>(tracks.size()); i++) {
    const Track& tr = tracks[i];
    if (tr.detection < 0) continue;
    const cv::Rect2f& box = detections[tr.detection].box;
    // The box and around it, where its pixels may come from or go to.
    const float mx = 0.4f * box.width, my = 0.4f * box.height;
    const cv::Rect r = cv::Rect(cv::Rect2f(box.x - mx, box.y - my, box.width + 2 * mx, box.height + 2 * my)) & whole;
    if (r.width < 2 || r.height < 2) continue;
    frame.grey(r, grey_);
    Sightings& seen = sightings_[tr.id];
    if (seen.ring.empty()) seen.ring.resize(std::size_t(std::max(1, p_.flat_frames)));
    const Sighting* oldest = nullptr;
    for (const Sighting& x : seen.ring)
      if (x.frame >= 0 && frames_ - x.frame <= p_.flat_frames && (!oldest || x.frame < oldest->frame)) oldest = &x;
    if (oldest)
      if (const auto motion = roadMotion(oldest->road, oldest->ego, road, ego)) {
        FlatnessScores measured;
        const Flatness f = judgeFlatness(oldest->crop, oldest->box, GreyCrop{grey_, r.tl()}, box, *motion, road,
                                         p_.flatness, &measured);
        // Too little motion since then to tell (at 25 fps a frame's step
        // is a pixel or less): no verdict.
        if (std::min(measured.parallax_upright, measured.parallax_moved) >= p_.flatness.min_parallax) {
          stats_.flat_tests++;
          if (f == Flatness::Flat) {
            stats_.flat++;
            seen.votes++;
          } else if (f == Flatness::Upright) {
            stats_.upright++;
            seen.votes = std::max(0, seen.votes - 1);
          }
          // Hysteresis: suppressed at flat_votes, back once the votes are gone.
          if (seen.votes >= p_.flat_votes && !tr.suppressed) {
            stats_.flat_suppressed++;
            tracker_.suppress(i, true);
          } else if (seen.votes == 0 && tr.suppressed) {
            tracker_.suppress(i, false);
          }
        }
      }
    Sighting& now = seen.ring[seen.next];
    seen.next = (seen.next + 1) % seen.ring.size();
    std::swap(now.crop.pixels, grey_);  // grey_ keeps the older buffer for the next crop
    now.crop.origin = r.tl();
    now.box = box;
    now.ego = ego;
    now.road = road;
    now.frame = frames_;
  }
}

const std::vector<TrackedObject>& RoadUserTracker::update(double t, const std::vector<det::Detection>* detections,
                                                           FrameRegions* frame, const EgoPose* ego,
                                                           const GroundPlane* road) {
  tracker_.setGeometry(ego, road);
  if (frame && !frame->size().empty()) tracker_.setFrameSize(frame->size());
  tracker_.predict(t);
  if (detections) tracker_.associate(*detections);
  else tracker_.skipDetection();
  if (p_.flat_votes > 0 && detections && frame && ego && road && !frame->size().empty())
    testFlatness(*detections, *frame, *ego, *road);

  const bool visual = p_.visual && frame && !frame->size().empty();
  for (auto& entry : models_) entry.second.age++;
  if (visual) {
    const std::vector<Track>& tracks = tracker_.tracks();
    // Fresh models of the tracks detected in this frame.
    for (const Track& tr : tracks)
      if (tr.detection >= 0) buildModel(tr, (*detections)[tr.detection].box, *frame);
    const cv::Rect2f whole(0, 0, float(frame->size().width), float(frame->size().height));
    // Places already taken this frame: by a detection, or by an earlier find.
    taken_.clear();
    for (const Track& tr : tracks)
      if (tr.detection >= 0) taken_.push_back(tr.box);
    for (int index : tracker_.unmatchedTracks()) {
      const Track& tr = tracks[index];
      if (tr.state == TrackState::Tentative && detections &&
          (tr.object_class != det::ObjectClass::Pedestrian || tr.missed_searches >= p_.tentative_bridge))
        continue;
      if (tr.misses >= p_.search_misses) continue;  // not found for a while: it coasts
      if ((tr.box & whole).area() < 0.6f * tr.box.area()) continue;  // leaving the picture
      auto it = models_.find(tr.id);
      if (it == models_.end() || !it->second.tracker->ready()) continue;
      VisualTracker& v = *it->second.tracker;
      const cv::Rect r = v.region(tr.box, frame->size());
      if (r.empty()) continue;
      stats_.searches++;
      cv::Rect2f found;
      double confidence = 0;
      if (!v.track(frame->bgr(r), r.tl(), tr.box, found, confidence)) continue;
      // On an object another track has: a duplicate, left to die out.
      bool duplicate = false;
      for (const cv::Rect2f& b : taken_) duplicate = duplicate || det::intersectionOverUnion(b, found) > p_.max_shared;
      if (duplicate) continue;
      stats_.finds++;
      taken_.push_back(found);
      tracker_.correct(index, found);
    }
  }

  const std::vector<TrackedObject>& report = tracker_.finish();
  for (int id : tracker_.removedIds()) {
    models_.erase(id);
    sightings_.erase(id);
  }
  if (visual && detections) {
    // Tracks born this frame: their first model.
    for (const Track& tr : tracker_.tracks())
      if (tr.hits == 1 && tr.detection >= 0 && tr.age == 1) buildModel(tr, (*detections)[tr.detection].box, *frame);
  }
  frames_++;
  return report;
}

}  // namespace ppd::track
