// Detection quality as PASCAL VOC measures it: detections of a class, best
// score first, matched greedily to unmatched ground-truth boxes at IoU >= 0.5;
// average precision is the area under the interpolated precision-recall
// curve (all points, VOC 2010 on). Ground truth marked `ignore` (too small,
// mostly hidden, or KITTI's DontCare) neither counts as missed nor makes a
// detection on it false.
#pragma once

#include "ppd/camera.hpp"
#include "ppd/detect/detection.hpp"

#include <string>
#include <vector>

namespace ppd::det {

struct TruthBox {
  cv::Rect2f box;
  ObjectClass object_class = ObjectClass::None;
  bool ignore = false;
};

struct ApResult {
  double ap = 0;
  int truths = 0;      // boxes that count
  int detections = 0;  // of the class
  int true_positives = 0, false_positives = 0;
  double precision = 0, recall = 0;  // over all detections
};

// Per frame the detections and the truth; only `object_class` is scored.
ApResult averagePrecision(const std::vector<std::vector<Detection>>& detections,
                          const std::vector<std::vector<TruthBox>>& truth, ObjectClass object_class,
                          float iou = 0.5f);

// KITTI object labels (label_2/*.txt): Car, Van, Truck -> vehicle,
// Pedestrian -> pedestrian, Cyclist -> cyclist, DontCare and the rest ignored;
// boxes under `min_height` pixels or occluded "largely" (2) and worse are ignored.
std::vector<TruthBox> readKittiLabels(const std::string& path, float min_height = 25);

// The colour camera (P2: fx, fy, cx, cy) of a KITTI object calib/*.txt, for
// frames of `size`; throws std::runtime_error when the file has no P2.
Intrinsics readKittiColourCamera(const std::string& path, cv::Size size);
// The frame ids (file stems) of DIR/image_2/*.png, sorted.
std::vector<std::string> kittiFrameIds(const std::string& dir);

}  // namespace ppd::det
