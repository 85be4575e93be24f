#include "ppd/overlay/scene.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>

namespace ppd::overlay {

namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

int roundi(double v) { return int(std::lround(v)); }

const Rgba kPanel{0, 0, 0, 175};
const Rgba kText{255, 255, 255, 255};
const Rgba kDarkText{16, 16, 16, 255};
const Rgba kBanner{196, 28, 28, 220};

}  // namespace

Rect intersect(const Rect& a, const Rect& b) {
  // In 64 bits: a rectangle may reach past INT_MAX.
  const int64_t x0 = std::max<int64_t>(a.x, b.x), y0 = std::max<int64_t>(a.y, b.y);
  const int64_t x1 = std::min(int64_t(a.x) + a.w, int64_t(b.x) + b.w);
  const int64_t y1 = std::min(int64_t(a.y) + a.h, int64_t(b.y) + b.h);
  if (x1 <= x0 || y1 <= y0) return {int(std::clamp<int64_t>(x0, INT32_MIN, INT32_MAX)), 0, 0, 0};
  return {int(x0), int(y0), int(x1 - x0), int(y1 - y0)};
}

TextTile textTile(const std::string& text, int height, int thickness) {
  const double scale = cv::getFontScaleFromHeight(kFont, std::max(1, height), thickness);
  int baseline = 0;
  const cv::Size sz = cv::getTextSize(text, kFont, scale, thickness, &baseline);
  TextTile t;
  const int margin = thickness + 1;
  t.width = sz.width + 2 * margin;
  t.height = sz.height + baseline + 2 * margin;
  t.baseline_x = margin;
  t.baseline_y = sz.height + margin;
  return t;
}

void fitText(std::string& text, int& height, int stroke, int max_width, int min_height) {
  while (height > min_height && textTile(text, height, stroke).width > max_width) height--;
  if (textTile(text, height, stroke).width <= max_width) return;
  while (text.size() > 1 && textTile(text + "..", height, stroke).width > max_width) text.pop_back();
  text += "..";
}

Rgba classColour(ObjectClass c, TrackState s) {
  if (s == TrackState::Lost) return {160, 160, 160, 255};
  switch (c) {
    case ObjectClass::Pedestrian:
      return {255, 96, 32, 255};
    case ObjectClass::Vehicle:
      return {40, 220, 255, 255};
    case ObjectClass::Cyclist:
      return {255, 220, 0, 255};
    default:
      return {200, 120, 255, 255};
  }
}

const char* className(ObjectClass c, VehicleType v) {
  // The most a label can say: a vehicle's type when known (the vocabulary's names).
  if (c == ObjectClass::None) return "object";
  if (c == ObjectClass::Vehicle && v != VehicleType::None) return vehicleTypeName(v);
  return objectClassName(c);
}

Composer::Metrics Composer::metrics(int frame_height, double scale) {
  Metrics m;
  m.s = std::max(0.1, frame_height / 720.0 * scale);
  m.margin = std::max(4, roundi(12 * m.s));
  m.pad = std::max(2, roundi(4 * m.s));
  m.line = std::max(1, roundi(2 * m.s));
  m.label_h = std::max(11, roundi(16 * m.s));
  m.label_stroke = std::max(1, roundi(m.label_h / 11.0));
  m.hud_h = std::max(16, roundi(32 * m.s));
  m.hud_stroke = std::max(2, roundi(m.hud_h / 12.0));
  m.banner_h = std::max(12, roundi(22 * m.s));
  m.banner_stroke = std::max(1, roundi(m.banner_h / 10.0));
  m.map_side = std::max(80, roundi(200 * m.s));
  return m;
}

void Composer::reset() {
  frame_ = 0;
  trails_.clear();
  path_.clear();
  shown_events_.clear();
  shown_.clear();
  scene_.clear();
}

std::size_t Composer::trailLength(uint64_t id) const {
  auto it = trails_.find(id);
  return it == trails_.end() ? 0 : it->second.points.size();
}

void Composer::updateHistory(const FrameInput& in) {
  frame_++;
  const std::size_t keep = std::max(1u, opt_.trail_length);
  for (const Box& b : in.boxes) {
    // A track out of the picture (empty box: coasting on the road alone)
    // has no place in it: its trail stops.
    if (!b.tracked || b.w <= 0 || b.h <= 0) continue;
    Trail& t = trails_[b.id];
    const Point p{b.x + b.w / 2, b.y + b.h, std::max(b.w, b.h)};
    // A trail joins only places the object can have moved between: a step
    // longer than the box itself (the track taken up again elsewhere, a
    // box that jumped to another object) starts the trail again.
    if (!t.points.empty()) {
      const Point& q = t.points.back();
      if (std::hypot(double(p.x - q.x), double(p.y - q.y)) > std::max(p.size, q.size)) t.points.clear();
    }
    t.points.push_back(p);
    while (t.points.size() > keep) t.points.pop_front();
    t.last_frame = frame_;
  }
  // A track unseen for a trail's length has no trail left to show; past
  // the bound the longest unseen goes first.
  for (auto it = trails_.begin(); it != trails_.end();)
    it = frame_ - it->second.last_frame > keep ? trails_.erase(it) : std::next(it);
  while (trails_.size() > kMaxTrails) {
    auto oldest = std::min_element(trails_.begin(), trails_.end(),
                                   [](const auto& a, const auto& b) { return a.second.last_frame < b.second.last_frame; });
    trails_.erase(oldest);
  }

  if (in.ego.present && std::isfinite(in.ego.x) && std::isfinite(in.ego.z)) {
    const double step = std::max(0.5, opt_.map_range / 100.0);
    if (path_.empty() || std::hypot(in.ego.x - path_.back().x, in.ego.z - path_.back().z) >= step)
      path_.push_back({in.ego.x, in.ego.z});
    while (path_.size() > kMaxPath) path_.pop_front();
  }

  // Events stay `event_hold` s after their last update; a step back in
  // time (a seek, a new segment) forgets them.
  for (const Event& e : in.events) {
    auto it = std::find_if(shown_events_.begin(), shown_events_.end(),
                           [&](const Shown& s) { return s.event.id == e.id; });
    if (it != shown_events_.end())
      *it = {e, in.time + opt_.event_hold};
    else
      shown_events_.push_back({e, in.time + opt_.event_hold});
  }
  shown_events_.erase(std::remove_if(shown_events_.begin(), shown_events_.end(),
                                     [&](const Shown& s) {
                                       return s.until < in.time || s.until - in.time > opt_.event_hold + 1e-6;
                                     }),
                      shown_events_.end());
  while (shown_events_.size() > kMaxEvents) shown_events_.erase(shown_events_.begin());
  shown_.clear();
  for (const Shown& s : shown_events_) shown_.push_back(s.event);
}

void Composer::addLabel(const std::string& text, int height, int stroke, const Box& box, const Rgba& fg,
                        const Rgba& bg) {
  std::string t = text;
  int h = height;
  fitText(t, h, stroke, scene_.width - 2 * m_.pad, std::min(h, 8));
  const TextTile tile = textTile(t, h, stroke);
  const int w = tile.width + 2 * m_.pad, lh = tile.height + m_.pad;
  // Above the box; where that covers a label already placed (boxes close
  // together far ahead), below it, then stacked further up or down; with
  // no free place, the one least covered. Inside the frame in any case.
  const int candidates[][2] = {{box.x, box.y - lh},          {box.x, box.y + box.h},
                               {box.x, box.y - 2 * lh},      {box.x, box.y + box.h + lh},
                               {box.x, box.y - 3 * lh},      {box.x, box.y}};
  Rect best;
  long best_cover = -1;
  for (const auto& c : candidates) {
    Rect r{std::clamp(c[0], 0, std::max(0, scene_.width - w)), std::clamp(c[1], 0, std::max(0, scene_.height - lh)),
           w, lh};
    long cover = 0;
    for (const Rect& o : labels_) {
      const Rect i = intersect(r, o);
      cover += long(i.w) * i.h;
    }
    if (best_cover < 0 || cover < best_cover) {
      best = r;
      best_cover = cover;
    }
    if (cover == 0) break;
  }
  labels_.push_back(best);
  Primitive p;
  p.type = Primitive::Type::Fill;
  p.rect = best;
  p.colour = bg;
  scene_.prims.push_back(p);
  p.type = Primitive::Type::Text;
  p.rect = {best.x + m_.pad, best.y + m_.pad / 2, tile.width, tile.height};
  p.colour = fg;
  p.text = std::move(t);
  p.text_height = h;
  p.thickness = stroke;
  scene_.prims.push_back(std::move(p));
}

void Composer::drawBoxes(const FrameInput& in) {
  // The outlines first, then the labels over them, the nearest (tallest)
  // box's first: they get the best places.
  order_.clear();
  for (std::size_t i = 0; i < in.boxes.size(); i++) {
    const Box& b = in.boxes[i];
    if (b.w <= 0 || b.h <= 0) continue;  // out of the picture
    const bool tentative = b.tracked && b.state == TrackState::Tentative;
    Primitive p;
    p.type = Primitive::Type::Outline;
    p.rect = {b.x, b.y, b.w, b.h};
    p.thickness = tentative || b.state == TrackState::Lost || !b.tracked ? std::max(1, m_.line / 2) : m_.line;
    p.colour = classColour(b.cls, b.state);
    scene_.prims.push_back(p);
    if (!tentative) order_.push_back(i);
  }
  std::stable_sort(order_.begin(), order_.end(),
                   [&](std::size_t a, std::size_t b) { return in.boxes[a].h > in.boxes[b].h; });
  labels_.clear();
  char label[96];
  for (std::size_t i : order_) {
    const Box& b = in.boxes[i];
    if (b.tracked)
      std::snprintf(label, sizeof label, "%s %llu%s", className(b.cls, b.vehicle), (unsigned long long)b.id,
                    b.state == TrackState::Lost ? " lost" : "");
    else
      std::snprintf(label, sizeof label, "%s %.2f", className(b.cls, b.vehicle), double(b.score));
    Rgba bg = classColour(b.cls, b.state);
    bg.a = 210;
    addLabel(label, m_.label_h, m_.label_stroke, b, kDarkText, bg);
  }
}

void Composer::drawTrails(const FrameInput& in) {
  const int thickness = std::max(1, m_.line);
  for (const Box& b : in.boxes) {
    if (!b.tracked || b.state == TrackState::Tentative || b.w <= 0 || b.h <= 0) continue;
    auto it = trails_.find(b.id);
    if (it == trails_.end() || it->second.points.size() < 2) continue;
    const auto& pts = it->second.points;
    Primitive p;
    p.type = Primitive::Type::Line;
    p.thickness = thickness;
    p.colour = classColour(b.cls, b.state);
    for (std::size_t i = 1; i < pts.size(); i++) {
      p.rect.x = pts[i - 1].x;
      p.rect.y = pts[i - 1].y;
      p.x1 = pts[i].x;
      p.y1 = pts[i].y;
      scene_.prims.push_back(p);
    }
  }
}

void Composer::drawHud(const FrameInput& in) {
  if (!in.ego.present) return;
  char big[48], small[64];
  std::snprintf(big, sizeof big, "%.0f km/h", std::isfinite(in.ego.speed) ? std::max(0.0, in.ego.speed * 3.6) : 0.0);
  // Rounded first: no "-0.0" while cruising.
  const double accel = std::isfinite(in.ego.accel) ? std::round(in.ego.accel * 10) / 10 : 0.0;
  std::snprintf(small, sizeof small, "%+.1f m/s^2%s", accel == 0 ? 0.0 : accel,
                in.ego.valid ? "" : "  (predicted)");
  // The panel's width from the widest values, so that it does not jump
  // as the numbers change.
  const TextTile wide = textTile("888 km/h", m_.hud_h, m_.hud_stroke);
  const TextTile big_tile = textTile(big, m_.hud_h, m_.hud_stroke);
  const TextTile small_tile = textTile(small, m_.label_h, m_.label_stroke);
  const int bar_h = std::max(3, roundi(6 * m_.s));
  const int inner = std::max({wide.width, big_tile.width, small_tile.width});
  Rect panel{m_.margin, m_.margin, inner + 2 * m_.pad, big_tile.height + small_tile.height + bar_h + 5 * m_.pad};
  panel.w = std::min(panel.w, scene_.width - 2 * m_.margin);
  Primitive p;
  p.type = Primitive::Type::Fill;
  p.rect = panel;
  p.colour = kPanel;
  scene_.prims.push_back(p);

  p.clip = panel;
  p.type = Primitive::Type::Text;
  p.colour = kText;
  p.rect = {panel.x + m_.pad, panel.y + m_.pad, big_tile.width, big_tile.height};
  p.text = big;
  p.text_height = m_.hud_h;
  p.thickness = m_.hud_stroke;
  scene_.prims.push_back(p);
  p.rect = {panel.x + m_.pad, p.rect.y + big_tile.height + m_.pad, small_tile.width, small_tile.height};
  p.text = small;
  p.text_height = m_.label_h;
  p.thickness = m_.label_stroke;
  scene_.prims.push_back(p);

  // Acceleration bar: from the centre, right (green) speeding up, left (red)
  // braking, full at 0.6 g.
  const int bar_y = p.rect.y + small_tile.height + m_.pad * 3 / 2;
  const int bar_w = panel.w - 2 * m_.pad, centre = panel.x + m_.pad + bar_w / 2;
  p = Primitive();
  p.clip = panel;
  p.type = Primitive::Type::Fill;
  p.rect = {panel.x + m_.pad, bar_y, bar_w, bar_h};
  p.colour = {90, 90, 90, 200};
  scene_.prims.push_back(p);
  const double a = std::isfinite(in.ego.accel) ? std::clamp(in.ego.accel / 5.9, -1.0, 1.0) : 0.0;
  const int len = roundi(std::abs(a) * bar_w / 2);
  if (len > 0) {
    p.rect = {a > 0 ? centre : centre - len, bar_y, len, bar_h};
    p.colour = a > 0 ? Rgba{60, 220, 60, 255} : Rgba{255, 60, 40, 255};
    scene_.prims.push_back(p);
  }
  p.rect = {centre - std::max(1, m_.line / 2), bar_y - 1, std::max(1, m_.line), bar_h + 2};
  p.colour = kText;
  scene_.prims.push_back(p);
}

void Composer::drawMap(const FrameInput& in) {
  if (!in.ego.present) return;
  const int side = std::min({m_.map_side, scene_.width / 3, scene_.height / 2});
  if (side < 20) return;
  const Rect panel{scene_.width - m_.margin - side, m_.margin, side, side};
  Primitive p;
  p.type = Primitive::Type::Fill;
  p.rect = panel;
  p.colour = kPanel;
  scene_.prims.push_back(p);
  p.type = Primitive::Type::Outline;
  p.thickness = 1;
  p.colour = {200, 200, 200, 255};
  scene_.prims.push_back(p);

  // The ego a quarter of the side above the bottom, heading up.
  const int cx = panel.x + side / 2, cy = panel.y + side * 3 / 4;
  const double ppm = (side * 0.75 - m_.pad) / std::max(1.0, opt_.map_range);
  const auto toMap = [&](double ex, double ez, int& u, int& v) {
    u = cx + roundi(std::clamp(ex * ppm, -1e5, 1e5));
    v = cy - roundi(std::clamp(ez * ppm, -1e5, 1e5));
  };
  p.clip = panel;
  p.type = Primitive::Type::Line;
  p.thickness = std::max(1, m_.line);
  p.colour = {255, 255, 255, 255};
  const double c = std::cos(in.ego.yaw), s = std::sin(in.ego.yaw);
  int pu = 0, pv = 0;
  bool have = false;
  auto drawTo = [&](double wx, double wz) {
    const double dx = wx - in.ego.x, dz = wz - in.ego.z;
    int u, v;
    toMap(dx * c - dz * s, dx * s + dz * c, u, v);
    if (have) {
      p.rect.x = pu;
      p.rect.y = pv;
      p.x1 = u;
      p.y1 = v;
      scene_.prims.push_back(p);
    }
    pu = u;
    pv = v;
    have = true;
  };
  for (const WorldPoint& w : path_) drawTo(w.x, w.z);
  if (have) drawTo(in.ego.x, in.ego.z);

  // The ego: a triangle pointing ahead.
  const int e = std::max(4, roundi(8 * m_.s));
  p.colour = {60, 220, 60, 255};
  const int tri[3][2] = {{cx, cy - e}, {cx - e * 2 / 3, cy + e / 2}, {cx + e * 2 / 3, cy + e / 2}};
  for (int i = 0; i < 3; i++) {
    p.rect.x = tri[i][0];
    p.rect.y = tri[i][1];
    p.x1 = tri[(i + 1) % 3][0];
    p.y1 = tri[(i + 1) % 3][1];
    scene_.prims.push_back(p);
  }

  // Tracked objects where the road puts them.
  const int dot = std::max(3, roundi(7 * m_.s));
  p.type = Primitive::Type::Fill;
  for (const Box& b : in.boxes) {
    if (!b.tracked || b.state == TrackState::Tentative || !std::isfinite(b.ego_x) || !std::isfinite(b.ego_z))
      continue;
    int u, v;
    toMap(b.ego_x, b.ego_z, u, v);
    p.rect = {u - dot / 2, v - dot / 2, dot, dot};
    p.colour = classColour(b.cls, b.state);
    scene_.prims.push_back(p);
  }

  char range[32];
  std::snprintf(range, sizeof range, "%.0f m", opt_.map_range);
  const TextTile tile = textTile(range, m_.label_h, m_.label_stroke);
  p.type = Primitive::Type::Text;
  p.rect = {panel.x + m_.pad, panel.y + m_.pad, tile.width, tile.height};
  p.colour = {200, 200, 200, 255};
  p.text = range;
  p.text_height = m_.label_h;
  p.thickness = m_.label_stroke;
  scene_.prims.push_back(p);
  // The range mark: a tick at map_range ahead.
  p = Primitive();
  p.clip = panel;
  p.type = Primitive::Type::Fill;
  p.rect = {cx - side / 10, cy - roundi(opt_.map_range * ppm), side / 5, 1};
  p.colour = {200, 200, 200, 160};
  scene_.prims.push_back(p);
}

void Composer::drawEvents(const FrameInput& in) {
  int bottom = scene_.height - m_.margin;
  char conf[32];
  unsigned drawn = 0;
  for (auto it = shown_.rbegin(); it != shown_.rend() && drawn < opt_.max_banners; ++it, ++drawn) {
    std::string text = it->type;
    for (char& ch : text) ch = ch == '-' || ch == '_' ? ' ' : char(std::toupper((unsigned char)ch));
    std::snprintf(conf, sizeof conf, "  %.0f%%", std::clamp(it->confidence, 0.0, 1.0) * 100);
    text += "  cause: ";
    text += it->cause == ObjectClass::None ? "none" : className(it->cause, VehicleType::None);
    text += conf;
    int h = m_.banner_h;
    fitText(text, h, m_.banner_stroke, scene_.width - 2 * m_.margin - 2 * m_.pad, std::min(h, 9));
    const TextTile tile = textTile(text, h, m_.banner_stroke);
    const int w = tile.width + 2 * m_.pad, bh = tile.height + m_.pad;
    const int y = bottom - bh;
    if (y < 0) break;
    const int x = std::max(0, (scene_.width - w) / 2);
    Primitive p;
    p.type = Primitive::Type::Fill;
    p.rect = {x, y, w, bh};
    p.colour = kBanner;
    scene_.prims.push_back(p);
    p.type = Primitive::Type::Text;
    p.rect = {x + m_.pad, y + m_.pad / 2, tile.width, tile.height};
    p.colour = kText;
    p.text = std::move(text);
    p.text_height = h;
    p.thickness = m_.banner_stroke;
    scene_.prims.push_back(std::move(p));
    bottom = y - m_.pad;
  }
}

const Scene& Composer::compose(const FrameInput& in) {
  scene_.clear();
  scene_.width = in.width;
  scene_.height = in.height;
  m_ = metrics(in.height, opt_.scale);
  updateHistory(in);
  if (in.width <= 0 || in.height <= 0) return scene_;
  if (opt_.trails) drawTrails(in);
  if (opt_.boxes) drawBoxes(in);
  if (opt_.map) drawMap(in);
  if (opt_.hud) drawHud(in);
  if (opt_.events) drawEvents(in);
  return scene_;
}

}  // namespace ppd::overlay
