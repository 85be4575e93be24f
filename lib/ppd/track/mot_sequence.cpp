#include "ppd/track/mot_sequence.hpp"

#include <map>

namespace ppd::track {

std::vector<MotBox> trackMotDetections(const std::vector<MotBox>& detections, const TrackerParams& params,
                                       double fps) {
  std::map<int, std::vector<det::Detection>> frames;
  for (const MotBox& b : detections) {
    det::Detection d;
    d.box = cv::Rect2f(float(b.box.x), float(b.box.y), float(b.box.width), float(b.box.height));
    d.object_class = det::ObjectClass::Pedestrian;
    d.score = float(b.confidence);
    frames[b.frame].push_back(d);
  }
  std::vector<MotBox> result;
  if (frames.empty()) return result;
  MultiObjectTracker tracker(params);
  const std::vector<det::Detection> none;
  for (int f = frames.begin()->first; f <= frames.rbegin()->first; f++) {
    const auto it = frames.find(f);
    for (const TrackedObject& o : tracker.update(f / fps, it == frames.end() ? none : it->second)) {
      MotBox r;
      r.frame = f;
      r.id = o.id;
      r.box = cv::Rect2d(o.box.x, o.box.y, o.box.width, o.box.height);
      r.confidence = o.score;
      result.push_back(r);
    }
  }
  return result;
}

}  // namespace ppd::track
