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

void suppressNested(std::vector<Detection>& d, ObjectClass object_class, float share) {
  // The class's boxes, best first; the others keep their places.
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < d.size(); i++)
    if (d[i].object_class == object_class) order.push_back(i);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return d[a].score > d[b].score; });
  std::vector<char> drop(d.size(), 0);
  std::vector<std::size_t> kept;
  for (std::size_t i : order) {
    const cv::Rect2f& b = d[i].box;
    for (std::size_t k : kept) {
      const float smaller = std::min(b.area(), d[k].box.area());
      if (smaller > 0 && (b & d[k].box).area() >= share * smaller) {
        drop[i] = 1;
        break;
      }
    }
    if (!drop[i]) kept.push_back(i);
  }
  std::size_t n = 0;
  for (std::size_t i = 0; i < d.size(); i++)
    if (!drop[i]) d[n++] = d[i];
  d.resize(n);
}

}  // namespace ppd::det
