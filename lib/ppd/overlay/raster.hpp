// Puts a Scene on a video frame in place, in any 8-bit format whose
// colour components can be addressed one by one (planar, semi-planar and
// packed YUV, packed RGB, grey): only the touched pixels are read and
// written, and each primitive's colour is converted to the frame's once.
#pragma once

#include "ppd/overlay/scene.hpp"

#include <opencv2/core.hpp>

#include <cstdint>
#include <list>
#include <string>
#include <unordered_map>

namespace ppd::overlay {

// One colour component of a frame: component (x, y) of the full-size frame
// is at data + (y >> y_shift) * stride + (x >> x_shift) * pixel_stride.
struct Component {
  uint8_t* data = nullptr;
  int pixel_stride = 1;
  int stride = 0;
  int x_shift = 0, y_shift = 0;
};

struct Canvas {
  int width = 0, height = 0;
  // R, G, B, or Y, U, V when `yuv`; grey: just Y (n = 1).
  Component comp[3];
  int n = 3;
  bool yuv = false;
  double kr = 0.299, kb = 0.114;  // YUV matrix (BT.601 by default)
  bool full_range = false;         // YUV range: 0-255 or 16-235 / 16-240
};

class Rasteriser {
 public:
  explicit Rasteriser(std::size_t text_cache = 128) : cache_limit_(text_cache) {}
  void draw(const Scene& scene, const Canvas& canvas);
  std::size_t cachedTexts() const { return cache_.size(); }

 private:
  struct Value {
    uint8_t v[3];
    uint8_t alpha;
  };
  Value convert(const Rgba& c, const Canvas& canvas) const;
  void fill(const Canvas& cv, Rect r, const Value& v) const;
  void line(const Canvas& cv, int x0, int y0, int x1, int y1, int thickness, const Rect& clip, const Value& v) const;
  void blendMask(const Canvas& cv, const cv::Mat& mask, int x, int y, const Rect& clip, const Value& v) const;
  const cv::Mat& textMask(const std::string& text, int height, int thickness);

  struct Cached {
    cv::Mat mask;
    std::list<std::string>::iterator lru;
  };
  std::size_t cache_limit_;
  std::list<std::string> lru_;  // most recent first
  std::unordered_map<std::string, Cached> cache_;
  std::string key_;
};

}  // namespace ppd::overlay
