#include "ppd/detect/evaluation.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace ppd::det {

ApResult averagePrecision(const std::vector<std::vector<Detection>>& detections,
                          const std::vector<std::vector<TruthBox>>& truth, ObjectClass cls, float iou) {
  struct Scored {
    float score;
    std::size_t frame, index;
  };
  std::vector<Scored> all;
  ApResult r;
  const std::size_t frames = std::min(detections.size(), truth.size());
  for (std::size_t f = 0; f < frames; f++) {
    for (std::size_t i = 0; i < detections[f].size(); i++)
      if (detections[f][i].object_class == cls) all.push_back({detections[f][i].score, f, i});
    for (const TruthBox& t : truth[f]) r.truths += t.object_class == cls && !t.ignore;
  }
  std::stable_sort(all.begin(), all.end(), [](const Scored& a, const Scored& b) { return a.score > b.score; });
  std::vector<std::vector<char>> used(frames);
  for (std::size_t f = 0; f < frames; f++) used[f].assign(truth[f].size(), 0);
  std::vector<double> precision, recall;
  int tp = 0, fp = 0;
  for (const Scored& s : all) {
    const Detection& d = detections[s.frame][s.index];
    // The best-overlapping truth of the class (counted or ignored).
    int best = -1;
    float best_iou = iou;
    for (std::size_t t = 0; t < truth[s.frame].size(); t++) {
      const TruthBox& g = truth[s.frame][t];
      // DontCare regions (ignored, no class) absorb detections of any class.
      if (g.object_class != cls && !(g.ignore && g.object_class == ObjectClass::None)) continue;
      const float o = intersectionOverUnion(d.box, g.box);
      if (o >= best_iou && !(used[s.frame][t] && !g.ignore)) {
        best_iou = o;
        best = int(t);
      }
    }
    if (best >= 0 && truth[s.frame][std::size_t(best)].ignore) continue;  // neither right nor wrong
    r.detections++;
    if (best >= 0) {
      used[s.frame][std::size_t(best)] = 1;
      tp++;
    } else {
      fp++;
    }
    precision.push_back(double(tp) / (tp + fp));
    recall.push_back(r.truths ? double(tp) / r.truths : 0.0);
  }
  r.true_positives = tp;
  r.false_positives = fp;
  r.precision = tp + fp ? double(tp) / (tp + fp) : 0.0;
  r.recall = r.truths ? double(tp) / r.truths : 0.0;
  // Area under the precision envelope (precision made monotone from the right).
  for (std::size_t i = precision.size(); i-- > 1;) precision[i - 1] = std::max(precision[i - 1], precision[i]);
  double prev_recall = 0;
  for (std::size_t i = 0; i < precision.size(); i++) {
    r.ap += (recall[i] - prev_recall) * precision[i];
    prev_recall = recall[i];
  }
  return r;
}

std::vector<TruthBox> readKittiLabels(const std::string& path, float min_height) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read labels " + path);
  std::vector<TruthBox> out;
  for (std::string line; std::getline(in, line);) {
    std::istringstream s(line);
    std::string type;
    float truncated, alpha, x0, y0, x1, y1;
    int occluded;
    if (!(s >> type >> truncated >> occluded >> alpha >> x0 >> y0 >> x1 >> y1)) continue;
    TruthBox t;
    t.box = cv::Rect2f(x0, y0, x1 - x0, y1 - y0);
    if (type == "Car" || type == "Van" || type == "Truck") t.object_class = ObjectClass::Vehicle;
    else if (type == "Pedestrian") t.object_class = ObjectClass::Pedestrian;
    else if (type == "Cyclist") t.object_class = ObjectClass::Cyclist;
    t.ignore = t.object_class == ObjectClass::None || t.box.height < min_height || occluded >= 2;
    out.push_back(t);
  }
  return out;
}

Intrinsics readKittiColourCamera(const std::string& path, cv::Size size) {
  std::ifstream in(path);
  Intrinsics k;
  for (std::string line; std::getline(in, line);)
    if (line.rfind("P2:", 0) == 0) {
      std::istringstream s(line.substr(3));
      double v[12] = {};
      for (double& x : v) s >> x;
      k.fx = v[0];
      k.cx = v[2];
      k.fy = v[5];
      k.cy = v[6];
    }
  if (!(k.fx > 0)) throw std::runtime_error("no P2 in " + path);
  k.width = size.width;
  k.height = size.height;
  return k;
}

std::vector<std::string> kittiFrameIds(const std::string& dir) {
  std::vector<std::string> ids;
  for (const auto& e : std::filesystem::directory_iterator(dir + "/image_2"))
    if (e.path().extension() == ".png") ids.push_back(e.path().stem().string());
  std::sort(ids.begin(), ids.end());
  return ids;
}

}  // namespace ppd::det
