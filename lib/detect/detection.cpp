#include "ppd/detect/detection.hpp"

#include <algorithm>

namespace ppd::det {

bool roadUserOfCocoClass(int coco_id, ObjectClass& c, VehicleType& v) {
  v = VehicleType::None;
  switch (coco_id) {
    case 0: c = ObjectClass::Pedestrian; return true;
    case 1:
    case 3: c = ObjectClass::Cyclist; return true;
    case 2: c = ObjectClass::Vehicle; v = VehicleType::Car; return true;
    case 5: c = ObjectClass::Vehicle; v = VehicleType::Bus; return true;
    case 7: c = ObjectClass::Vehicle; v = VehicleType::Truck; return true;
    default: c = ObjectClass::None; return false;
  }
}

float intersectionOverUnion(const cv::Rect2f& a, const cv::Rect2f& b) {
  const float inter = (a & b).area();
  const float uni = a.area() + b.area() - inter;
  return uni > 0 ? inter / uni : 0.0f;
}

void suppressOverlaps(std::vector<Detection>& d, float iou) {
  std::stable_sort(d.begin(), d.end(), [](const Detection& a, const Detection& b) { return a.score > b.score; });
  std::size_t kept = 0;
  for (std::size_t i = 0; i < d.size(); i++) {
    bool suppressed = false;
    for (std::size_t k = 0; k < kept && !suppressed; k++)
      suppressed = d[k].object_class == d[i].object_class && intersectionOverUnion(d[k].box, d[i].box) > iou;
    if (!suppressed) d[kept++] = d[i];
  }
  d.resize(kept);
}

}  // namespace ppd::det
