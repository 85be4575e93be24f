#include "ppd/events/evaluation.hpp"

#include <algorithm>

namespace ppd::ev {

Counts match(const std::vector<Detection>& detections, const std::vector<LabelledInterval>& labels,
             Overlap overlap) {
  std::vector<const Detection*> order;
  for (const Detection& d : detections) order.push_back(&d);
  std::stable_sort(order.begin(), order.end(),
                   [](const Detection* a, const Detection* b) { return a->confidence > b->confidence; });
  std::vector<bool> used(labels.size(), false);
  Counts c;
  for (const Detection* d : order) {
    int best = -1;
    double best_v = 0;
    for (std::size_t i = 0; i < labels.size(); i++) {
      if (used[i]) continue;
      const Interval di{d->start, d->end}, li{labels[i].start, labels[i].end};
      const double v = overlap == Overlap::IoU ? iou(di, li) : coverage(di, li);
      const bool ok = overlap == Overlap::IoU ? v >= 0.5 : v > 0.5;
      if (ok && v > best_v) {
        best_v = v;
        best = int(i);
      }
    }
    if (best >= 0) {
      used[std::size_t(best)] = true;
      c.tp++;
    } else {
      c.fp++;
    }
  }
  c.fn = int(std::count(used.begin(), used.end(), false));
  return c;
}

Model learnModel(const SubEventModel& subevents, const std::vector<Clip>& clips,
                 const std::vector<std::string>& events, bool incremental) {
  Model m;
  m.subevents = subevents;
  for (const std::string& e : events) teach(m, e, clips, incremental);
  return m;
}

}  // namespace ppd::ev
