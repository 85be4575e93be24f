// The real-footage scorer (tools/eval_real.hpp, run by tools/eval-real.sh)
// on tiny inputs with known answers, and the committed labels file read by it.
#include "../../tools/eval_real.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

using namespace ppd::evalreal;

namespace {

Frame frame(long k, double speed, std::vector<TrackBox> tracks = {}) {
  Frame f;
  f.k = k;
  f.has_speed = true;
  f.speed = speed;
  f.tracks = std::move(tracks);
  return f;
}

TrackBox box(uint64_t id, int x, int w, const char* state = "confirmed") {
  TrackBox b;
  b.id = id;
  b.x = x;
  b.y = 100;
  b.w = w;
  b.h = w;
  b.state = state;
  return b;
}

}  // namespace

TEST(EvalReal, EventsMatchByTypeAndOverlapOneToOne) {
  const std::vector<LabelEvent> labels = {
      {"overtaken", 3.0, 5.0, true},
      {"overtaken", 6.0, 7.0, false},  // optional
      {"cut-in", 1.0, 2.0, true},
  };
  const std::vector<DetEvent> det = {
      {"overtaken", 4.5, 8.0},   // overlaps both overtakens: IoU 0.5/5 with the first, 1/3.5 with the second
      {"overtaken", 3.2, 4.8},   // IoU 0.8 with the first: takes it
      {"cut-in", 2.5, 3.0},      // no overlap with the cut-in: false
      {"tailgating", 1.0, 2.0},  // a type with no label: false
  };
  const EventMatch m = matchEvents(labels, det);
  EXPECT_EQ(m.found, 1);
  EXPECT_EQ(m.found_iou03, 1);
  EXPECT_EQ(m.optional_matched, 1);  // the first detection falls to the optional label
  EXPECT_EQ(m.false_events, 2);
  EXPECT_EQ(m.missed, 1);  // the cut-in
}

TEST(EvalReal, TheWidestIntervalDecidesOverlapTheNominalOneIoU) {
  LabelEvent l{"overtaken", 3.0, 5.0, true};
  l.match_end = 6.8;
  EventMatch m = matchEvents({l}, {{"overtaken", 5.2, 8.0}});
  EXPECT_EQ(m.found, 1);
  EXPECT_EQ(m.found_iou03, 0);  // no overlap with 3.0-5.0
  m = matchEvents({l}, {{"overtaken", 6.9, 8.0}});
  EXPECT_EQ(m.found, 0);
  EXPECT_EQ(m.missed, 1);
  EXPECT_EQ(m.false_events, 1);
}

TEST(EvalReal, OptionalLabelsAreNeitherMissedNorFalse) {
  const std::vector<LabelEvent> labels = {{"overtaken", 0.0, 1.8, false}};
  EventMatch m = matchEvents(labels, {});
  EXPECT_EQ(m.missed, 0);
  EXPECT_EQ(m.false_events, 0);
  m = matchEvents(labels, {{"overtake", 0.5, 1.0}});  // the wrong type: false
  EXPECT_EQ(m.false_events, 1);
  EXPECT_EQ(m.optional_matched, 0);
}

TEST(EvalReal, ScoresSpeedDistanceSecondsAndTracks) {
  RunInput in;
  in.label.name = "synthetic";
  in.label.kind = "dashcam";
  in.label.set = "untouched";
  in.label.fps = 10;
  in.label.speed_kmh = 90;  // 25 m/s
  in.label.vehicles = 2;
  in.label.min_width_px = 32;
  in.label.events = {{"overtaken", 1.0, 2.0, true}};
  // 25 frames (2.5 s): second 0 reads 20 m/s (72 km/h), second 1 reads 30
  // (108 km/h), the last half second 25: relative errors -0.2, +0.2, 0.
  for (long k = 0; k < 25; k++) {
    const double v = k < 10 ? 20 : k < 20 ? 30 : 25;
    std::vector<TrackBox> t;
    // Track 1 on car A all along; track 2 duplicates it (same box) in
    // frames 3-9 (7 frames), and again in 12-13; track 3 is tentative on it;
    // track 4 is a small far box; track 5 is car B.
    t.push_back(box(1, 100, 60));
    if ((k >= 3 && k <= 9) || k == 12 || k == 13) t.push_back(box(2, 102, 60));
    t.push_back(box(3, 100, 60, "tentative"));
    t.push_back(box(4, 400, 20));
    if (k >= 15) t.push_back(box(5, 600, 80));
    in.frames.push_back(frame(k, v, t));
  }
  in.label_speed.assign(25, 25.0);
  in.label_distance = 25.0 * 24 / 10;  // 60 m
  in.diary_distance = 66;
  in.diary_stopped = 0.5;
  in.events = {{"overtaken", 1.5, 2.5}, {"sudden-acceleration", 0.9, 1.1}};

  const ClipScore s = scoreClip(in);
  EXPECT_EQ(s.frames, 25);
  EXPECT_DOUBLE_EQ(s.duration, 2.5);
  EXPECT_NEAR(s.speed_mean_pct, 0.0, 1e-9);
  EXPECT_NEAR(s.speed_rms_pct, 100 * std::sqrt((10 * 0.04 + 10 * 0.04) / 25), 1e-9);
  EXPECT_EQ(s.seconds, 3);       // the last half second counts (5 frames >= fps / 2)
  EXPECT_EQ(s.band_seconds, 2);  // 108 and 90 km/h; not 72
  EXPECT_NEAR(s.distance_pct, 10.0, 1e-9);
  EXPECT_DOUBLE_EQ(s.stopped, 0.5);
  EXPECT_EQ(s.found, 1);
  EXPECT_EQ(s.found_iou03, 1);  // IoU 0.5 / 1.5
  EXPECT_EQ(s.false_events, 1);
  EXPECT_EQ(s.missed, 0);
  EXPECT_EQ(s.track_ids, 4);        // 1, 2, 4, 5 confirmed
  EXPECT_EQ(s.track_ids_sized, 3);  // 4 is narrower than 32 px
  EXPECT_EQ(s.duplicate_frames, 7);
  EXPECT_EQ(s.jumps, 0);
}

TEST(EvalReal, ABoxHandedToAnotherObjectIsAJump) {
  // Track 1 drifts 10 px a frame, then is handed to a box 300 px aside;
  // track 2 disappears for a frame and comes back far away (not a jump: not
  // boxed on two frames in a row); track 3 jumps but is tentative; track 4
  // is lost at its predicted box, then found again 300 px aside (a jump).
  std::vector<Frame> frames;
  for (long k = 0; k < 6; k++) {
    Frame f;
    f.k = k;
    const int x1 = k < 4 ? 100 + 10 * int(k) : 430;
    f.tracks.push_back({1, x1, 50, 60, 40, "confirmed"});
    if (k != 2) f.tracks.push_back({2, k < 2 ? 500 : 100, 50, 60, 40, "confirmed"});
    f.tracks.push_back({3, k % 2 ? 0 : 400, 50, 60, 40, "tentative"});
    f.tracks.push_back({4, k < 3 ? 700 : 1000, 200, 60, 40, k == 2 ? "lost" : "confirmed"});
    frames.push_back(f);
  }
  EXPECT_EQ(boxJumps(frames), 2);
}

TEST(EvalReal, KittiPosesGiveSpeedPerFrameAndPathLength) {
  // Three poses: 1 m forward, then 3-4-0 m sideways and up (5 m).
  const std::string poses =
      "1 0 0 0 0 1 0 0 0 0 1 0\n"
      "1 0 0 0 0 1 0 0 0 0 1 1\n"
      "1 0 0 3 0 1 0 4 0 0 1 1\n"
      "1 0 0 9 0 1 0 9 0 0 1 9\n";
  double dist = 0;
  const auto v = posesSpeeds(poses, 10, 3, dist);
  ASSERT_EQ(v.size(), 3u);
  EXPECT_TRUE(std::isnan(v[0]));
  EXPECT_DOUBLE_EQ(v[1], 10);
  EXPECT_DOUBLE_EQ(v[2], 50);
  EXPECT_DOUBLE_EQ(dist, 6);
  EXPECT_THROW(posesSpeeds(poses, 10, 5, dist), std::runtime_error);
}

TEST(EvalReal, MetaLinesGiveFrameIndexSpeedAndTracks) {
  const auto rec = ppd::Json::parse(
      R"({"version":1,"pts":1240000000,"ego_motion":{"speed":24.5},)"
      R"("tracks":[{"id":7,"x":10,"y":20,"w":30,"h":40,"state":"confirmed"}]})");
  const Frame f = parseMetaLine(rec, 25);
  EXPECT_EQ(f.k, 31);
  EXPECT_TRUE(f.has_speed);
  EXPECT_DOUBLE_EQ(f.speed, 24.5);
  ASSERT_EQ(f.tracks.size(), 1u);
  EXPECT_EQ(f.tracks[0].id, 7u);
  EXPECT_EQ(f.tracks[0].w, 30);
  EXPECT_EQ(f.tracks[0].state, "confirmed");
}

// The committed labels: every clip readable, with an untouched set, events
// inside their clips, and the overtaken car of solidWhiteRight labelled.
TEST(EvalReal, CommittedLabelsAreConsistent) {
  const char* root = std::getenv("PPD_SOURCE_ROOT");
  ASSERT_NE(root, nullptr);
  std::ifstream in(std::string(root) + "/tests/data/real-footage.json");
  ASSERT_TRUE(in);
  std::stringstream text;
  text << in.rdbuf();
  const auto labels = parseLabels(ppd::Json::parse(text.str()));
  ASSERT_EQ(labels.size(), 7u);
  int untouched = 0, required_overtaken_swr = 0;
  for (const ClipLabel& L : labels) {
    SCOPED_TRACE(L.name);
    EXPECT_GT(L.frames, 0);
    if (L.set == "untouched") untouched++;
    for (const LabelEvent& e : L.events) {
      EXPECT_GE(e.start, 0);
      EXPECT_LE(e.end, L.frames / L.fps + 1e-9);
      if (L.name == "solidWhiteRight" && e.type == "overtaken" && e.required) required_overtaken_swr++;
    }
    if (L.kind == "kitti") {
      EXPECT_TRUE(L.events.empty());
    }
    if (L.kind == "dashcam") {
      EXPECT_GT(L.speed_kmh, 60);
      EXPECT_LT(L.speed_kmh, 130);
    }
  }
  EXPECT_EQ(untouched, 1);  // KITTI 06: the others have been looked at (the labels' "tuning")
  EXPECT_EQ(required_overtaken_swr, 1);
}
