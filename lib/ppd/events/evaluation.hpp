// Scoring detected events against labelled ones (paper section 8.3): a
// detection is correct when it overlaps an unmatched label of the same event
// by more than half, one to one.
#pragma once

#include "ppd/events/recogniser.hpp"

#include <string>
#include <vector>

namespace ppd::ev {

struct Counts {
  int tp = 0, fp = 0, fn = 0;
  double precision() const { return tp + fp ? double(tp) / (tp + fp) : 1.0; }
  double recall() const { return tp + fn ? double(tp) / (tp + fn) : 1.0; }
  double f1() const {
    const double p = precision(), r = recall();
    return p + r > 0 ? 2 * p * r / (p + r) : 0.0;
  }
  Counts& operator+=(const Counts& o) {
    tp += o.tp;
    fp += o.fp;
    fn += o.fn;
    return *this;
  }
};

enum class Overlap {
  IoU,       // intersection over union >= 0.5
  Coverage,  // more than half of the label covered
};

// Detections and labels of one event in one clip; detections matched in order
// of confidence to the best unmatched label.
Counts match(const std::vector<Detection>& detections, const std::vector<LabelledInterval>& labels,
             Overlap overlap);

// Learns a model with these sub-event classifiers from clips: each event in
// `events` is taught from all the clips (its labels positive, every other
// candidate negative). `incremental`: by ITI, one example at a time in the
// clips' order; else the batch tree (the same tree, faster).
Model learnModel(const SubEventModel& subevents, const std::vector<Clip>& clips,
                 const std::vector<std::string>& events, bool incremental);

}  // namespace ppd::ev
