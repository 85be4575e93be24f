// Multi-object tracking scores as the MOTChallenge tools compute them (the
// py-motmetrics rules, which reproduce the MATLAB devkit), and the paper's
// single-object measures (section 8.2.3).
//
// CLEAR MOT (Bernardin & Stiefelhagen 2008), frame by frame, a pair
// matchable when IoU >= min_iou:
//  1. every ground-truth object keeps the hypothesis it was last matched to
//     (in any earlier frame) if that one is here and still matchable;
//  2. the rest are matched by a minimum-cost assignment on 1 - IoU;
//     a match to another hypothesis than the object's last one is an
//     identity switch.
// Unmatched objects are misses (FN), unmatched hypotheses false positives.
// A fragmentation is a run of misses between two matches of an object.
// MT / PT / ML: objects matched in >= 80 %, 20-80 %, < 20 % of their frames.
// MOTA = 1 - (FN + FP + IDSW) / GT boxes; MOTP = mean 1 - IoU of the matches.
//
// Identity scores (Ristani et al. 2016): one global one-to-one matching of
// ground-truth to result trajectories that maximises the frames in which a
// pair is matchable (IDTP); IDP = IDTP / result boxes, IDR = IDTP / GT
// boxes, IDF1 = 2 IDTP / (GT boxes + result boxes).
#pragma once

#include "ppd/track/mot_format.hpp"

#include <vector>

namespace ppd::track {

struct MotMetrics {
  int frames = 0;
  int gt_tracks = 0, result_tracks = 0;  // distinct ids scored
  int gt_boxes = 0, result_boxes = 0;
  int matches = 0;  // true positives, identity switches included
  int false_positives = 0, misses = 0, id_switches = 0, fragmentations = 0;
  int mostly_tracked = 0, partially_tracked = 0, mostly_lost = 0;
  double mota = 0, motp = 0, recall = 0, precision = 0;
  int idtp = 0, idfp = 0, idfn = 0;
  double idf1 = 0, idp = 0, idr = 0;
  int dropped_gt = 0, dropped_results = 0;  // removed by the ground-truth rules below
};

// Before scoring, as the MOTChallenge evaluation does: ground-truth boxes
// with conf < 1 are dropped (marked not to be scored); with MOT16-style
// ground truth (class ids), result boxes matched in their frame to a
// distractor (person on vehicle, static person, distractor, reflection) or
// to a box of negative visibility are dropped, and only pedestrians (class
// 1) stay in the ground truth. Ids must be unique within a frame in both
// inputs (std::invalid_argument otherwise). Frames may come in any order.
MotMetrics evaluateMot(const std::vector<MotBox>& ground_truth, const std::vector<MotBox>& result,
                       double min_iou = 0.5);

// The paper's measures for one tracked object: over the frames of the
// ground-truth track, the VOC overlap |A ∩ B| / |A ∪ B| with the result box
// of that frame (0 where the result has none); `accuracy` is its mean and
// `success_rate` the fraction of frames where it exceeds `success_overlap`.
// Ids are ignored: pass the boxes of one track each.
struct SingleObjectScore {
  int frames = 0;
  int successes = 0;
  double accuracy = 0, success_rate = 0;
};
SingleObjectScore scoreSingleObject(const std::vector<MotBox>& truth_track, const std::vector<MotBox>& result_track,
                                    double success_overlap = 0.5);

// IoU of two boxes in double precision; 0 if either is empty.
double boxOverlap(const cv::Rect2d& a, const cv::Rect2d& b);

}  // namespace ppd::track
