// What ppdoverlay draws, as a list of primitives computed from one frame's
// analysis (ego motion, boxes, events) and a little history: boxes with
// class and track id, short trails of the tracks, a HUD with the ego speed
// and acceleration, a top-down map of the ego trajectory with the tracked
// objects around it, and a banner per event while it is shown. Sizes follow
// the frame height (720 rows: scale 1). No pixels here: raster.hpp puts the
// scene on a frame of any 8-bit format.
#pragma once

#include "ppd/vocabulary.hpp"

#include <cstdint>
#include <deque>
#include <iterator>
#include <string>
#include <unordered_map>
#include <vector>

namespace ppd::overlay {

struct Rgba {
  uint8_t r = 0, g = 0, b = 0, a = 255;  // a: opacity
};

struct Rect {
  int x = 0, y = 0, w = 0, h = 0;
  bool empty() const { return w <= 0 || h <= 0; }
  bool contains(int px, int py) const { return px >= x && py >= y && px < x + w && py < y + h; }
};

Rect intersect(const Rect& a, const Rect& b);

// One drawing operation. Text is placed by the top-left corner of its tile
// (textTile gives the tile's size); every primitive is cut to `clip`.
struct Primitive {
  enum class Type { Fill, Outline, Line, Text };
  Type type = Type::Fill;
  Rect rect;              // Fill, Outline; Text: the tile
  int x1 = 0, y1 = 0;     // Line: the end (rect.x, rect.y is the start)
  int thickness = 1;      // Outline, Line; Text: stroke width
  Rgba colour;
  std::string text;       // Text
  int text_height = 0;    // Text: cap height, px
  Rect clip{0, 0, 1 << 30, 1 << 30};
};

// The tile a text takes: cap height `height` px, stroke `thickness` px.
struct TextTile {
  int width = 0, height = 0;  // the tile
  int baseline_x = 0, baseline_y = 0;  // where the text's origin is in it
};
TextTile textTile(const std::string& text, int height, int thickness);

struct Scene {
  int width = 0, height = 0;
  std::vector<Primitive> prims;  // in drawing order
  // Reuses the vector's memory.
  void clear() { prims.clear(); }
};

using ppd::ObjectClass;
using ppd::VehicleType;
enum class TrackState { Tentative = 0, Confirmed = 1, Lost = 2 };

// A box: a track (tracked) or, on frames without tracks, a detection.
struct Box {
  uint64_t id = 0;
  bool tracked = false;
  ObjectClass cls = ObjectClass::None;
  VehicleType vehicle = VehicleType::None;
  int x = 0, y = 0, w = 0, h = 0;
  float score = 0;
  TrackState state = TrackState::Confirmed;
  double ego_x = 0, ego_z = 0;  // m, ego frame (NaN: unknown)
  bool has_ground = false;
};

struct Ego {
  bool present = false;  // a PpdEgoMotionMeta was on the frame
  bool valid = false;    // measured, not predicted
  double x = 0, z = 0, yaw = 0;  // drive frame, m, rad (positive right)
  double speed = 0;              // m/s
  double accel = 0;              // longitudinal, m/s²
};

struct Event {
  uint64_t id = 0;
  std::string type;
  ObjectClass cause = ObjectClass::None;
  double confidence = 0;
};

struct FrameInput {
  int width = 0, height = 0;
  double time = 0;  // s, running time (for how long events stay)
  Ego ego;
  std::vector<Box> boxes;
  std::vector<Event> events;  // recognised or updated on this frame
};

struct Options {
  bool boxes = true, trails = true, hud = true, map = true, events = true;
  unsigned trail_length = 30;  // frames of a track's trail
  double event_hold = 5.0;     // s an event's banner stays after its last update
  double map_range = 50.0;     // m ahead of the ego shown on the map
  double scale = 1.0;          // sizes relative to the frame height's default
  // Event banners stacked at once, the latest first; more would cover the
  // road (five covered a third of a 360-row picture). The others stay in
  // shownEvents() and come back as these go.
  unsigned max_banners = 2;
};

// Limits of the history, whatever the stream holds.
constexpr std::size_t kMaxTrails = 256;
constexpr std::size_t kMaxPath = 512;
constexpr std::size_t kMaxEvents = 6;

// Keeps the history (trails, ego path, shown events) frame by frame and
// composes each frame's scene. Not thread-safe; one per stream.
class Composer {
 public:
  explicit Composer(const Options& o = Options()) : opt_(o) {}
  void setOptions(const Options& o) { opt_ = o; }
  const Options& options() const { return opt_; }

  // Updates the history with `in` and lays out its scene.
  const Scene& compose(const FrameInput& in);
  void reset();

  std::size_t trailCount() const { return trails_.size(); }
  std::size_t trailLength(uint64_t id) const;
  std::size_t pathLength() const { return path_.size(); }
  const std::vector<Event>& shownEvents() const { return shown_; }

  // Sizes at a frame height, for tests and the layout.
  struct Metrics {
    double s;        // scale factor
    int margin, pad, line, label_h, label_stroke, hud_h, hud_stroke, banner_h, banner_stroke, map_side;
  };
  static Metrics metrics(int frame_height, double scale);

 private:
  struct Point {
    int x, y;
    int size;  // the larger side of the box it came from
  };
  struct Trail {
    std::deque<Point> points;
    uint64_t last_frame = 0;
  };
  struct WorldPoint {
    double x, z;
  };
  struct Shown {
    Event event;
    double until;
  };

  void updateHistory(const FrameInput& in);
  void addLabel(const std::string& text, int height, int stroke, const Box& box, const Rgba& fg, const Rgba& bg);
  void drawBoxes(const FrameInput& in);
  void drawTrails(const FrameInput& in);
  void drawHud(const FrameInput& in);
  void drawMap(const FrameInput& in);
  void drawEvents(const FrameInput& in);

  Options opt_;
  Scene scene_;
  Metrics m_{};
  uint64_t frame_ = 0;
  std::unordered_map<uint64_t, Trail> trails_;
  std::deque<WorldPoint> path_;
  std::vector<Shown> shown_events_;
  std::vector<Event> shown_;
  std::vector<std::size_t> order_;  // boxes by height, reused
  std::vector<Rect> labels_;        // labels placed on this frame
};

// Colours and names the overlay uses for a class.
Rgba classColour(ObjectClass c, TrackState s);
const char* className(ObjectClass c, VehicleType v);
// `text` at cap height `height` fits in `max_width` px: the largest height
// not above `height` (down to `min_height`), then the text cut with "..".
void fitText(std::string& text, int& height, int stroke, int max_width, int min_height);

}  // namespace ppd::overlay
