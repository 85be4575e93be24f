#include "ppd/overlay/raster.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace ppd::overlay {

namespace {

inline uint8_t blend(uint8_t dst, uint8_t src, unsigned a) {
  return uint8_t((dst * (255u - a) + src * a + 127u) / 255u);
}

inline uint8_t clampByte(double v) { return uint8_t(std::clamp(std::lround(v), 0L, 255L)); }

Rect frameRect(const Canvas& c) { return {0, 0, c.width, c.height}; }

// The component samples a full-size rectangle covers.
struct Span {
  int x0, x1, y0, y1;  // inclusive
};
Span span(const Component& c, const Rect& r) {
  return {r.x >> c.x_shift, (r.x + r.w - 1) >> c.x_shift, r.y >> c.y_shift, (r.y + r.h - 1) >> c.y_shift};
}

// Cuts the segment to the rectangle [x_lo, x_hi] x [y_lo, y_hi]
// (Liang-Barsky); false when none of it is inside.
bool clipSegment(int& x0, int& y0, int& x1, int& y1, double x_lo, double y_lo, double x_hi, double y_hi) {
  const double dx = double(x1) - x0, dy = double(y1) - y0;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {x0 - x_lo, x_hi - x0, y0 - y_lo, y_hi - y0};
  double t0 = 0, t1 = 1;
  for (int i = 0; i < 4; i++) {
    if (p[i] == 0) {
      if (q[i] < 0) return false;
      continue;
    }
    const double t = q[i] / p[i];
    if (p[i] < 0)
      t0 = std::max(t0, t);
    else
      t1 = std::min(t1, t);
  }
  if (t0 > t1) return false;
  const int ax = int(std::lround(x0 + t0 * dx)), ay = int(std::lround(y0 + t0 * dy));
  x1 = int(std::lround(x0 + t1 * dx));
  y1 = int(std::lround(y0 + t1 * dy));
  x0 = ax;
  y0 = ay;
  return true;
}

}  // namespace

Rasteriser::Value Rasteriser::convert(const Rgba& c, const Canvas& canvas) const {
  Value v{{c.r, c.g, c.b}, c.a};
  if (!canvas.yuv) return v;
  const double r = c.r / 255.0, g = c.g / 255.0, b = c.b / 255.0;
  const double kr = canvas.kr, kb = canvas.kb, kg = 1 - kr - kb;
  const double y = kr * r + kg * g + kb * b;
  const double pb = (b - y) / (2 * (1 - kb)), pr = (r - y) / (2 * (1 - kr));
  if (canvas.full_range) {
    v.v[0] = clampByte(255 * y);
    v.v[1] = clampByte(128 + 255 * pb);
    v.v[2] = clampByte(128 + 255 * pr);
  } else {
    v.v[0] = clampByte(16 + 219 * y);
    v.v[1] = clampByte(128 + 224 * pb);
    v.v[2] = clampByte(128 + 224 * pr);
  }
  return v;
}

void Rasteriser::fill(const Canvas& cv, Rect r, const Value& v) const {
  r = intersect(r, frameRect(cv));
  if (r.empty() || v.alpha == 0) return;
  for (int i = 0; i < cv.n; i++) {
    const Component& c = cv.comp[i];
    const auto [x0, x1, y0, y1] = span(c, r);
    const uint8_t val = v.v[i];
    for (int y = y0; y <= y1; y++) {
      uint8_t* p = c.data + std::ptrdiff_t(y) * c.stride + std::ptrdiff_t(x0) * c.pixel_stride;
      if (v.alpha == 255 && c.pixel_stride == 1) {
        std::memset(p, val, std::size_t(x1 - x0 + 1));
      } else if (v.alpha == 255) {
        for (int x = x0; x <= x1; x++, p += c.pixel_stride) *p = val;
      } else {
        for (int x = x0; x <= x1; x++, p += c.pixel_stride) *p = blend(*p, val, v.alpha);
      }
    }
  }
}

void Rasteriser::line(const Canvas& cv, int x0, int y0, int x1, int y1, int thickness, const Rect& clip,
                      const Value& v) const {
  const Rect bounds = intersect(clip, frameRect(cv));
  if (bounds.empty()) return;
  const int t = std::max(1, thickness), h = t / 2;
  // Only the part of the segment that can touch the bounds is walked.
  if (!clipSegment(x0, y0, x1, y1, bounds.x - t, bounds.y - t, bounds.x + bounds.w + t, bounds.y + bounds.h + t))
    return;
  const int dx = std::abs(x1 - x0), dy = -std::abs(y1 - y0);
  const int sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1;
  int err = dx + dy;
  for (int x = x0, y = y0;;) {
    fill(cv, intersect({x - h, y - h, t, t}, bounds), v);
    if (x == x1 && y == y1) break;
    const int e2 = 2 * err;
    if (e2 >= dy) {
      err += dy;
      x += sx;
    }
    if (e2 <= dx) {
      err += dx;
      y += sy;
    }
  }
}

void Rasteriser::blendMask(const Canvas& cv, const cv::Mat& mask, int x, int y, const Rect& clip,
                           const Value& v) const {
  const Rect r = intersect(intersect({x, y, mask.cols, mask.rows}, clip), frameRect(cv));
  if (r.empty()) return;
  for (int i = 0; i < cv.n; i++) {
    const Component& c = cv.comp[i];
    const auto [x0, x1, y0, y1] = span(c, r);
    const uint8_t val = v.v[i];
    for (int yy = y0; yy <= y1; yy++) {
      // The mask row and column each component sample takes its cover
      // from: its first full-size pixel inside the drawn region.
      const int my = std::max(yy << c.y_shift, r.y) - y;
      const uint8_t* m = mask.ptr<uint8_t>(my);
      uint8_t* p = c.data + std::ptrdiff_t(yy) * c.stride + std::ptrdiff_t(x0) * c.pixel_stride;
      for (int xx = x0; xx <= x1; xx++, p += c.pixel_stride) {
        const unsigned cover = m[std::max(xx << c.x_shift, r.x) - x];
        if (cover) *p = blend(*p, val, v.alpha == 255 ? cover : cover * v.alpha / 255u);
      }
    }
  }
}

const cv::Mat& Rasteriser::textMask(const std::string& text, int height, int thickness) {
  key_.assign(text);
  key_ += '\x1f';
  key_ += std::to_string(height);
  key_ += '/';
  key_ += std::to_string(thickness);
  auto it = cache_.find(key_);
  if (it != cache_.end()) {
    lru_.splice(lru_.begin(), lru_, it->second.lru);
    return it->second.mask;
  }
  while (cache_.size() >= std::max<std::size_t>(1, cache_limit_)) {
    cache_.erase(lru_.back());
    lru_.pop_back();
  }
  const TextTile tile = textTile(text, height, thickness);
  cv::Mat mask(std::max(1, tile.height), std::max(1, tile.width), CV_8UC1, cv::Scalar(0));
  const double scale = cv::getFontScaleFromHeight(cv::FONT_HERSHEY_SIMPLEX, std::max(1, height), thickness);
  cv::putText(mask, text, {tile.baseline_x, tile.baseline_y}, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(255),
              thickness, cv::LINE_AA);
  lru_.push_front(key_);
  Cached& c = cache_[key_];
  c.mask = mask;
  c.lru = lru_.begin();
  return c.mask;
}

void Rasteriser::draw(const Scene& scene, const Canvas& canvas) {
  for (const Primitive& p : scene.prims) {
    const Value v = convert(p.colour, canvas);
    const Rect clip = intersect(p.clip, frameRect(canvas));
    switch (p.type) {
      case Primitive::Type::Fill:
        fill(canvas, intersect(p.rect, clip), v);
        break;
      case Primitive::Type::Outline: {
        const Rect& r = p.rect;
        const int t = std::max(1, std::min({p.thickness, r.w, r.h}));
        fill(canvas, intersect({r.x, r.y, r.w, t}, clip), v);
        fill(canvas, intersect({r.x, r.y + r.h - t, r.w, t}, clip), v);
        fill(canvas, intersect({r.x, r.y + t, t, r.h - 2 * t}, clip), v);
        fill(canvas, intersect({r.x + r.w - t, r.y + t, t, r.h - 2 * t}, clip), v);
        break;
      }
      case Primitive::Type::Line:
        line(canvas, p.rect.x, p.rect.y, p.x1, p.y1, p.thickness, clip, v);
        break;
      case Primitive::Type::Text:
        if (!p.text.empty()) blendMask(canvas, textMask(p.text, p.text_height, p.thickness), p.rect.x, p.rect.y, clip, v);
        break;
    }
  }
}

}  // namespace ppd::overlay
