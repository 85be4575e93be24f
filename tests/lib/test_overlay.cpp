// The overlay's drawing model (lib/ppd/overlay/scene.hpp) and rasteriser:
// where boxes, labels, banners go at 540 and 720 rows, the bounded history
// (trails, ego path, events on show), and pixels written in each layout of
// colour components, only where a primitive is.
#include "ppd/overlay/raster.hpp"
#include "ppd/overlay/scene.hpp"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <cmath>
#include <string>
#include <vector>

using namespace ppd::overlay;

namespace {

FrameInput frame(int w, int h, double t = 0) {
  FrameInput in;
  in.width = w;
  in.height = h;
  in.time = t;
  in.ego.present = in.ego.valid = true;
  in.ego.speed = 12.5;
  in.ego.accel = -3.0;
  return in;
}

Box track(uint64_t id, int x, int y, int w, int h) {
  Box b;
  b.id = id;
  b.tracked = true;
  b.cls = ObjectClass::Vehicle;
  b.vehicle = VehicleType::Car;
  b.x = x;
  b.y = y;
  b.w = w;
  b.h = h;
  b.ego_x = 1.0;
  b.ego_z = 15.0;
  return b;
}

// Every text tile and fill of a scene lies inside the frame.
void expectInsideFrame(const Scene& s) {
  const Rect f{0, 0, s.width, s.height};
  for (const Primitive& p : s.prims) {
    if (p.type != Primitive::Type::Text) continue;
    const Rect r = intersect(p.rect, f);
    EXPECT_EQ(r.w, p.rect.w) << "'" << p.text << "' cut at x " << p.rect.x << " w " << p.rect.w << " of " << s.width;
    EXPECT_EQ(r.h, p.rect.h) << "'" << p.text << "' cut at y " << p.rect.y << " h " << p.rect.h << " of " << s.height;
  }
}

std::size_t count(const Scene& s, Primitive::Type t) {
  std::size_t n = 0;
  for (const Primitive& p : s.prims) n += p.type == t;
  return n;
}

const Primitive* findText(const Scene& s, const std::string& needle) {
  for (const Primitive& p : s.prims)
    if (p.type == Primitive::Type::Text && p.text.find(needle) != std::string::npos) return &p;
  return nullptr;
}

}  // namespace

TEST(OverlayScene, BoxesHaveOutlinesAndLabelsWithClassAndId) {
  Composer c;
  FrameInput in = frame(1280, 720);
  in.boxes.push_back(track(17, 600, 380, 96, 80));
  const Scene& s = c.compose(in);
  bool outline = false;
  for (const Primitive& p : s.prims)
    outline |= p.type == Primitive::Type::Outline && p.rect.x == 600 && p.rect.y == 380 && p.rect.w == 96 &&
               p.rect.h == 80;
  EXPECT_TRUE(outline);
  const Primitive* label = findText(s, "car 17");
  ASSERT_NE(label, nullptr);
  EXPECT_LT(label->rect.y + label->rect.h, 380 + 2) << "the label sits above the box";
  EXPECT_NE(findText(s, "45 km/h"), nullptr);
  EXPECT_NE(findText(s, "-3.0 m/s^2"), nullptr);
}

TEST(OverlayScene, TextStaysInsideTheFrameAtItsEdgesAt540And720Rows) {
  for (int h : {540, 720}) {
    const int w = h * 16 / 9;
    Composer c;
    FrameInput in = frame(w, h);
    in.boxes.push_back(track(1, 0, 0, 60, 50));            // top-left corner: no room above
    in.boxes.push_back(track(123456789, w - 20, 100, 20, 40));  // right edge, long id
    in.boxes.push_back(track(3, 10, h - 12, 80, 12));       // bottom edge
    Event e;
    e.id = 1;
    e.type = "sudden-stop-pedestrian";
    e.cause = ObjectClass::Pedestrian;
    e.confidence = 0.87;
    in.events.push_back(e);
    const Scene& s = c.compose(in);
    expectInsideFrame(s);
    const Primitive* banner = findText(s, "SUDDEN STOP PEDESTRIAN");
    ASSERT_NE(banner, nullptr) << h;
    EXPECT_NE(banner->text.find("cause: pedestrian"), std::string::npos);
    EXPECT_NE(banner->text.find("87%"), std::string::npos);
    // Readable: label text at least 11 px, banners bigger.
    const Composer::Metrics m = Composer::metrics(h, 1.0);
    EXPECT_GE(m.label_h, 11);
    EXPECT_GE(banner->text_height, m.label_h);
  }
}

TEST(OverlayScene, SizesFollowTheFrameHeight) {
  const Composer::Metrics a = Composer::metrics(540, 1.0), b = Composer::metrics(1080, 1.0);
  EXPECT_LT(a.label_h, b.label_h);
  EXPECT_LT(a.map_side, b.map_side);
  EXPECT_LT(Composer::metrics(720, 1.0).hud_h, Composer::metrics(720, 2.0).hud_h);
}

TEST(OverlayScene, ALongBannerInANarrowFrameIsShrunkOrCut) {
  Composer c;
  FrameInput in = frame(200, 120);
  Event e;
  e.id = 4;
  e.type = "a-very-long-user-taught-event-name-that-cannot-fit";
  in.events.push_back(e);
  const Scene& s = c.compose(in);
  expectInsideFrame(s);
  EXPECT_EQ(c.shownEvents().size(), 1u);
}

TEST(OverlayScene, TrailsAreBoundedAndForgotten) {
  Options o;
  o.trail_length = 5;
  Composer c(o);
  for (int f = 0; f < 20; f++) {
    FrameInput in = frame(640, 360, f / 30.0);
    in.boxes.push_back(track(7, 100 + 3 * f, 100, 40, 30));
    if (f < 3) in.boxes.push_back(track(8, 300, 100, 40, 30));
    c.compose(in);
  }
  EXPECT_EQ(c.trailLength(7), 5u);
  EXPECT_EQ(c.trailLength(8), 0u) << "unseen for longer than a trail";
  EXPECT_EQ(c.trailCount(), 1u);

  // Lines for the 4 segments of the trail (a step of 13 px: no break).
  FrameInput in = frame(640, 360, 1.0);
  in.boxes.push_back(track(7, 170, 100, 40, 30));
  Options no_map = o;
  no_map.map = false;
  c.setOptions(no_map);
  EXPECT_EQ(count(c.compose(in), Primitive::Type::Line), 4u);

  // However many tracks come and go, the history stays bounded.
  Composer many;
  for (int f = 0; f < 400; f++) {
    FrameInput m = frame(640, 360, f / 30.0);
    for (int k = 0; k < 10; k++) m.boxes.push_back(track(uint64_t(f) * 10 + k, 10 * k, 100, 8, 8));
    m.ego.z = f * 2.0;
    many.compose(m);
  }
  EXPECT_LE(many.trailCount(), kMaxTrails);
  EXPECT_LE(many.pathLength(), kMaxPath);
}

// A trail follows its track only through places the object can have
// moved between (issue 24: trails jumped across the whole picture).
TEST(OverlayScene, ATrailBreaksWhereItsTrackJumps) {
  Options o;
  o.map = o.hud = o.events = false;
  Composer c(o);
  for (int f = 0; f < 6; f++) {
    FrameInput in = frame(640, 360, f / 30.0);
    in.boxes.push_back(track(4, 100 + 4 * f, 150, 40, 30));  // 4 px a frame: one trail
    c.compose(in);
  }
  ASSERT_EQ(c.trailLength(4), 6u);
  // The same id a frame later 400 px away: the old trail is not joined to it.
  FrameInput in = frame(640, 360, 6 / 30.0);
  in.boxes.push_back(track(4, 520, 150, 40, 30));
  const Scene& s = c.compose(in);
  EXPECT_EQ(c.trailLength(4), 1u);
  for (const Primitive& p : s.prims) {
    if (p.type != Primitive::Type::Line) continue;
    EXPECT_LE(std::hypot(double(p.x1 - p.rect.x), double(p.y1 - p.rect.y)), 40.0) << "a line across the jump";
  }
  // A step of under a box size joins on.
  in = frame(640, 360, 7 / 30.0);
  in.boxes.push_back(track(4, 545, 150, 40, 30));
  c.compose(in);
  EXPECT_EQ(c.trailLength(4), 2u);
  // A big box may move further in a frame than a small one.
  in = frame(640, 360, 8 / 30.0);
  in.boxes.push_back(track(4, 480, 120, 200, 150));
  c.compose(in);
  EXPECT_EQ(c.trailLength(4), 3u);
}

// A track that has left the picture has an empty box (ppdtrack coasts it on
// the road): no point of its trail at the frame's corner, no box, no label.
TEST(OverlayScene, ATrackOutOfThePictureAddsNoTrailPointAndNoBox) {
  Options o;
  o.map = o.hud = o.events = false;
  Composer c(o);
  for (int f = 0; f < 4; f++) {
    FrameInput in = frame(640, 360, f / 30.0);
    in.boxes.push_back(track(9, 560 + 10 * f, 200, 60, 50));
    c.compose(in);
  }
  ASSERT_EQ(c.trailLength(9), 4u);
  FrameInput in = frame(640, 360, 4 / 30.0);
  Box gone = track(9, 0, 0, 0, 0);
  gone.state = TrackState::Lost;
  in.boxes.push_back(gone);
  const Scene& s = c.compose(in);
  EXPECT_EQ(c.trailLength(9), 4u);
  EXPECT_EQ(count(s, Primitive::Type::Line), 0u);
  EXPECT_EQ(count(s, Primitive::Type::Outline), 0u);
  EXPECT_EQ(count(s, Primitive::Type::Text), 0u);
}

// However many events are on show, at most two banners are stacked (five
// covered a third of a 360-row picture); the latest are the ones drawn.
TEST(OverlayScene, AtMostTwoBannersTheLatest) {
  Options o;
  o.boxes = o.trails = o.hud = o.map = false;
  Composer c(o);
  const char* types[] = {"overtake", "cut-in", "overtaken", "near-collision", "tailgating"};
  FrameInput in = frame(640, 360, 3.0);
  for (uint64_t k = 0; k < 5; k++) {
    Event e;
    e.id = k + 1;
    e.type = types[k];
    e.cause = ObjectClass::Vehicle;
    e.confidence = 0.8;
    in.events.push_back(e);
  }
  const Scene& s = c.compose(in);
  EXPECT_EQ(c.shownEvents().size(), 5u);
  EXPECT_EQ(count(s, Primitive::Type::Fill), 2u);
  EXPECT_EQ(count(s, Primitive::Type::Text), 2u);
  EXPECT_NE(findText(s, "TAILGATING"), nullptr);
  EXPECT_NE(findText(s, "NEAR COLLISION"), nullptr);
  EXPECT_EQ(findText(s, "OVERTAKE "), nullptr);
  o.max_banners = 4;
  c.setOptions(o);
  in.events.clear();
  EXPECT_EQ(count(c.compose(in), Primitive::Type::Fill), 4u);
}

TEST(OverlayScene, EventsStayForTheHoldAndUpdatesReplaceThem) {
  Options o;
  o.event_hold = 2.0;
  Composer c(o);
  FrameInput in = frame(640, 360, 10.0);
  Event e;
  e.id = 3;
  e.type = "overtake";
  e.confidence = 0.5;
  in.events.push_back(e);
  c.compose(in);
  ASSERT_EQ(c.shownEvents().size(), 1u);
  in.events.clear();
  in.time = 11.0;
  c.compose(in);
  EXPECT_EQ(c.shownEvents().size(), 1u);
  e.confidence = 0.9;  // updated: the same id, held again
  in.events.push_back(e);
  in.time = 11.5;
  c.compose(in);
  ASSERT_EQ(c.shownEvents().size(), 1u);
  EXPECT_DOUBLE_EQ(c.shownEvents()[0].confidence, 0.9);
  in.events.clear();
  in.time = 13.4;
  c.compose(in);
  EXPECT_EQ(c.shownEvents().size(), 1u);
  in.time = 13.6;
  c.compose(in);
  EXPECT_TRUE(c.shownEvents().empty());

  // At most kMaxEvents at once; a step back in time forgets them.
  for (uint64_t k = 0; k < 10; k++) {
    e.id = 100 + k;
    in.events = {e};
    c.compose(in);
  }
  EXPECT_EQ(c.shownEvents().size(), kMaxEvents);
  in.events.clear();
  in.time = 1.0;
  c.compose(in);
  EXPECT_TRUE(c.shownEvents().empty());
}

TEST(OverlayScene, NothingSelectedDrawsNothing) {
  Options o;
  o.boxes = o.trails = o.hud = o.map = o.events = false;
  Composer c(o);
  FrameInput in = frame(640, 360);
  in.boxes.push_back(track(1, 10, 10, 50, 50));
  EXPECT_TRUE(c.compose(in).prims.empty());
}

namespace {

// A planar canvas over cv::Mats: I420 when `chroma_shift` is 1, else 4:4:4;
// or one packed 3-byte plane (RGB).
struct Planes {
  cv::Mat y, u, v, packed;
  Canvas canvas;
  Planes(int w, int h, bool yuv, int chroma_shift = 1) {
    canvas.width = w;
    canvas.height = h;
    canvas.yuv = yuv;
    if (yuv) {
      y = cv::Mat(h, w, CV_8UC1, cv::Scalar(100));
      u = cv::Mat(h >> chroma_shift, w >> chroma_shift, CV_8UC1, cv::Scalar(128));
      v = u.clone();
      cv::Mat* m[3] = {&y, &u, &v};
      for (int i = 0; i < 3; i++) {
        canvas.comp[i].data = m[i]->data;
        canvas.comp[i].stride = int(m[i]->step);
        canvas.comp[i].x_shift = canvas.comp[i].y_shift = i ? chroma_shift : 0;
      }
    } else {
      packed = cv::Mat(h, w, CV_8UC3, cv::Scalar(100, 100, 100));
      for (int i = 0; i < 3; i++) {
        canvas.comp[i].data = packed.data + i;
        canvas.comp[i].pixel_stride = 3;
        canvas.comp[i].stride = int(packed.step);
      }
    }
  }
};

Scene oneFill(int w, int h, Rect r, Rgba c) {
  Scene s;
  s.width = w;
  s.height = h;
  Primitive p;
  p.type = Primitive::Type::Fill;
  p.rect = r;
  p.colour = c;
  s.prims.push_back(p);
  return s;
}

}  // namespace

TEST(OverlayRaster, FillsConvertTheColourOnceToTheFramesMatrix) {
  Planes yuv(64, 32, true);
  Rasteriser r;
  r.draw(oneFill(64, 32, {10, 4, 8, 6}, {255, 0, 0, 255}), yuv.canvas);
  // BT.601 limited range red: Y 81, U 90, V 240.
  EXPECT_NEAR(yuv.y.at<uint8_t>(5, 12), 81, 1);
  EXPECT_NEAR(yuv.u.at<uint8_t>(3, 6), 90, 1);
  EXPECT_NEAR(yuv.v.at<uint8_t>(3, 6), 240, 1);
  EXPECT_EQ(cv::countNonZero(yuv.y != 100), 8 * 6) << "only the rectangle's luma";
  EXPECT_EQ(cv::countNonZero(yuv.u != 128), 4 * 3);

  Planes rgb(64, 32, false);
  r.draw(oneFill(64, 32, {-5, -5, 10, 10}, {10, 20, 30, 255}), rgb.canvas);  // cut at the corner
  EXPECT_EQ(rgb.packed.at<cv::Vec3b>(4, 4), cv::Vec3b(10, 20, 30));
  EXPECT_EQ(rgb.packed.at<cv::Vec3b>(5, 5), cv::Vec3b(100, 100, 100));

  // Half opacity blends.
  Planes grey(16, 16, false);
  r.draw(oneFill(16, 16, {0, 0, 16, 16}, {200, 200, 200, 128}), grey.canvas);
  EXPECT_NEAR(grey.packed.at<cv::Vec3b>(8, 8)[0], 150, 1);
}

TEST(OverlayRaster, TextLinesAndOutlinesTouchOnlyTheirPixels) {
  Planes p(320, 180, true);
  Scene s;
  s.width = 320;
  s.height = 180;
  Primitive t;
  t.type = Primitive::Type::Text;
  t.text = "car 17";
  t.text_height = 16;
  t.thickness = 1;
  const TextTile tile = textTile(t.text, 16, 1);
  t.rect = {20, 20, tile.width, tile.height};
  t.colour = {255, 255, 255, 255};
  s.prims.push_back(t);
  Primitive o;
  o.type = Primitive::Type::Outline;
  o.rect = {150, 60, 50, 40};
  o.thickness = 2;
  o.colour = {0, 255, 0, 255};
  s.prims.push_back(o);
  Primitive l;
  l.type = Primitive::Type::Line;
  l.rect = {10, 170};
  l.x1 = 300;
  l.y1 = 120;
  l.thickness = 3;
  l.colour = {255, 255, 0, 255};
  l.clip = {0, 0, 160, 180};  // only the left half
  s.prims.push_back(l);
  Rasteriser r;
  r.draw(s, p.canvas);
  r.draw(s, p.canvas);  // the second time from the cache
  EXPECT_EQ(r.cachedTexts(), 1u);

  const cv::Mat changed = p.y != 100;
  EXPECT_GT(cv::countNonZero(changed(cv::Rect(20, 20, tile.width, tile.height))), 40) << "the text";
  EXPECT_EQ(cv::countNonZero(changed(cv::Rect(0, 0, 320, 19))), 0) << "nothing above the text";
  EXPECT_NE(p.y.at<uint8_t>(60, 175), 100) << "outline top";
  EXPECT_NE(p.y.at<uint8_t>(99, 175), 100) << "outline bottom";
  EXPECT_NE(p.y.at<uint8_t>(80, 150), 100) << "outline left";
  EXPECT_NE(p.y.at<uint8_t>(80, 199), 100) << "outline right";
  EXPECT_EQ(p.y.at<uint8_t>(80, 175), 100) << "inside the outline";
  EXPECT_NE(p.y.at<uint8_t>(170, 10), 100) << "line start";
  EXPECT_EQ(cv::countNonZero(changed(cv::Rect(201, 101, 119, 79))), 0) << "line clipped, nothing right of it";
}

TEST(OverlayRaster, ComposedSceneOnAFrameLeavesFarPixelsAlone) {
  Composer c;
  FrameInput in = frame(1280, 720, 0);
  in.boxes.push_back(track(5, 500, 400, 120, 90));
  Planes p(1280, 720, true);
  Rasteriser r;
  r.draw(c.compose(in), p.canvas);
  const cv::Mat changed = p.y != 100;
  EXPECT_GT(cv::countNonZero(changed(cv::Rect(500, 400, 120, 90))), 0);
  EXPECT_EQ(cv::countNonZero(changed(cv::Rect(400, 200, 400, 150))), 0);
  EXPECT_EQ(cv::countNonZero(changed(cv::Rect(700, 500, 300, 200))), 0);
}

// Far boxes side by side: their labels do not cover each other.
TEST(OverlayScene, LabelsOfBoxesCloseTogetherDoNotOverlap) {
  Composer c;
  FrameInput in = frame(1280, 720);
  for (int k = 0; k < 4; k++) in.boxes.push_back(track(10 + k, 500 + 40 * k, 380, 30, 24));
  in.boxes.push_back(track(2, 100, 400, 200, 150));
  const Scene& s = c.compose(in);
  std::vector<Rect> labels;
  for (const Primitive& p : s.prims)
    if (p.type == Primitive::Type::Text && p.text.rfind("car ", 0) == 0) labels.push_back(p.rect);
  ASSERT_EQ(labels.size(), 5u);
  for (std::size_t i = 0; i < labels.size(); i++)
    for (std::size_t j = i + 1; j < labels.size(); j++)
      EXPECT_TRUE(intersect(labels[i], labels[j]).empty()) << i << " and " << j;
  expectInsideFrame(s);
}
