#include "ppd/track/road_user_tracker.hpp"

namespace ppd::track {

RoadUserTracker::RoadUserTracker(const RoadUserTrackerParams& p) : p_(p), tracker_(p.tracker) {}

void RoadUserTracker::reset() {
  tracker_.reset();
  models_.clear();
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

const std::vector<TrackedObject>& RoadUserTracker::update(double t, const std::vector<det::Detection>* detections,
                                                           FrameRegions* frame, const EgoPose* ego,
                                                           const GroundPlane* road) {
  tracker_.setGeometry(ego, road);
  if (frame && !frame->size().empty()) tracker_.setFrameSize(frame->size());
  tracker_.predict(t);
  if (detections) tracker_.associate(*detections);
  else tracker_.skipDetection();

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
      if (tr.state == TrackState::Tentative && detections) continue;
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
  for (int id : tracker_.removedIds()) models_.erase(id);
  if (visual && detections) {
    // Tracks born this frame: their first model.
    for (const Track& tr : tracker_.tracks())
      if (tr.hits == 1 && tr.detection >= 0 && tr.age == 1) buildModel(tr, (*detections)[tr.detection].box, *frame);
  }
  return report;
}

}  // namespace ppd::track
