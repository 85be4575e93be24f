// The simulator: deterministic, its ground truth matches what it renders,
// its ego motion matches the plan, and its scenarios label what they intend.
#include "ppd/sim/drive.hpp"
#include "ppd/sim/ground_truth.hpp"
#include "ppd/sim/renderer.hpp"

#include "test_paths.hpp"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

using namespace ppd::sim;

namespace {

std::string scenarioDir() { return ppd::test::sourceRoot() + "/scenarios"; }

Scenario parse(const std::string& text, uint64_t seed = 1) {
  return Scenario::fromJson(ppd::Json::parse(text), seed);
}

// One object on an empty straight road, ahead of a stopped ego.
Scenario single(ActorKind kind, double ahead, double lateral_lane) {
  Scenario s;
  s.duration = 0.2;
  s.road.lanes = 2;
  s.road.oncoming_lanes = 1;
  s.road.buildings = false;
  s.road.trees = false;
  s.road.segments = {{500, 0}};
  s.ego.lane = 0;
  s.ego.speed = 0;
  ActorSpec a;
  a.id = "only";
  a.kind = kind;
  a.ahead = ahead;
  a.lane = int(lateral_lane);
  a.speed = 0;
  if (kind == ActorKind::Pedestrian) {
    a.height = 1.75;
    a.width = 0.5;
    a.length = 0.3;
    a.right_side = true;
    a.kerb_offset = 0.8;
  }
  s.actors.push_back(a);
  return s;
}

cv::Rect tightBox(const cv::Mat& ids, int index) {
  cv::Mat mask = ids == (index % 65535 + 1);
  std::vector<cv::Point> pts;
  cv::findNonZero(mask, pts);
  return pts.empty() ? cv::Rect() : cv::boundingRect(pts);
}

}  // namespace

TEST(Scenario, RangesAreSampledBySeed) {
  const char* text = R"({"duration": [10, 20], "ego": {"speed": [5, 15]},
                         "actors": [{"id": "a", "kind": "car", "ahead": [20, 40]}]})";
  const Scenario a = parse(text, 7), b = parse(text, 7), c = parse(text, 8);
  EXPECT_EQ(a.duration, b.duration);
  EXPECT_EQ(a.ego.speed, b.ego.speed);
  EXPECT_EQ(a.actors[0].ahead, b.actors[0].ahead);
  EXPECT_NE(a.ego.speed, c.ego.speed);
  for (const Scenario* s : {&a, &c}) {
    EXPECT_GE(s->duration, 10);
    EXPECT_LE(s->duration, 20);
    EXPECT_GE(s->ego.speed, 5);
    EXPECT_LE(s->ego.speed, 15);
  }
}

TEST(Scenario, BadFilesAreClearErrors) {
  struct Case {
    const char* json;
    const char* mentions;
  };
  const Case cases[] = {
      {R"([])", "object"},
      {R"({"duration": "long"})", ".duration"},
      {R"({"duration": [5, 1]})", "lo <= hi"},
      {R"({"duration": -3})", "outside"},
      {R"({"road": {"lanes": 0}})", ".road.lanes"},
      {R"({"road": {"segments": [{"spiral": 3}]}})", ".road.segments[0]"},
      {R"({"ego": {"lane": 4}})", ".ego.lane"},
      {R"({"ego": {"plan": [{"fly": {}}]}})", "not a vehicle action"},
      {R"({"ego": {"plan": [{"brake": {"rate": 100}}]}})", "rate"},
      {R"({"ego": {"plan": [{"brake": {"when_actor_within": {"actor": "ghost", "distance": 5}}}]}})", "ghost"},
      {R"({"actors": [{"kind": "dragon"}]})", ".actors[0].kind"},
      {R"({"actors": [{"id": "x"}, {"id": "x"}]})", "twice"},
      {R"({"actors": [{"kind": "car", "lane": 7}]})", "lane"},
      {R"({"actors": [{"kind": "pedestrian", "plan": [{"cruise": {}}]}]})", "pedestrian action"},
      {R"({"version": 2})", "version"},
  };
  for (const Case& c : cases) {
    try {
      parse(c.json);
      ADD_FAILURE() << "accepted " << c.json;
    } catch (const ScenarioError& e) {
      EXPECT_NE(std::string(e.what()).find(c.mentions), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(Scenario::load("/no/such/file.json", 1), ScenarioError);
}

TEST(Road, ProjectInvertsAtOnStraightsAndArcs) {
  RoadSpec spec;
  spec.segments = {{50, 0}, {40, 1.0 / 30}, {30, 0}, {60, -1.0 / 25}, {20, 0}};
  const Road road(spec, Pose2{-1.75, 0, 0});
  for (double s = -20; s < 240; s += 3.7) {
    for (double d : {-6.0, -1.0, 0.0, 2.5, 7.0}) {
      const Pose2 p = road.at(s, d);
      double s2, d2;
      road.project(p.x, p.z, s + 3, 40, s2, d2);
      EXPECT_NEAR(s2, s, 1e-6) << "s=" << s << " d=" << d;
      EXPECT_NEAR(d2, d, 1e-6) << "s=" << s << " d=" << d;
    }
  }
  // Headings turn right on positive curvature.
  EXPECT_NEAR(road.centre(90).heading, 40.0 / 30, 1e-9);
}

TEST(Renderer, SameScenarioAndSeedGiveIdenticalFrames) {
  const std::string file = scenarioDir() + "/cut-in.json";
  cv::Mat hashes[3];
  for (int run = 0; run < 3; run++) {
    const uint64_t seed = run < 2 ? 5 : 6;
    Drive drive({Scenario::load(file, seed)});
    RenderOptions opt;
    opt.noise_sigma = 2.0;
    Renderer r(drive.camera(), 320, 180, seed, opt);
    cv::Mat img, all;
    for (long long n = 0; n < drive.frameCount(); n += 60) {
      r.render(drive.frame(n), drive.road(), img);
      all.push_back(img.reshape(1, 1));
    }
    hashes[run] = all;
  }
  EXPECT_EQ(cv::norm(hashes[0], hashes[1], cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(hashes[0], hashes[2], cv::NORM_L1), 0.0);
}

TEST(Renderer, GroundTruthBoxesMatchRenderedPixels) {
  for (ActorKind kind : {ActorKind::Car, ActorKind::Pedestrian}) {
    for (double range : {10.0, 30.0, 60.0}) {
      Drive drive({single(kind, range, 1)});
      Renderer r(drive.camera(), 1280, 720, 3);
      std::vector<ObjectView> views;
      cv::Mat img;
      r.render(drive.frame(0), drive.road(), img, &views);
      ASSERT_EQ(views.size(), 1u) << actorKindName(kind) << " at " << range;
      const cv::Rect tight = tightBox(r.idBuffer(), views[0].index);
      const cv::Rect& box = views[0].box;
      SCOPED_TRACE(std::string(actorKindName(kind)) + " at " + std::to_string(range) + " m");
      EXPECT_LE(std::abs(tight.x - box.x), 1);
      EXPECT_LE(std::abs(tight.y - box.y), 1);
      EXPECT_LE(std::abs(tight.br().x - box.br().x), 1);
      EXPECT_LE(std::abs(tight.br().y - box.br().y), 1);
      EXPECT_LT(views[0].occlusion, 0.01);
      EXPECT_GT(box.height, kind == ActorKind::Car ? 1108.5 * 1.5 / (range + 2.5) * 0.9 : 1108.5 * 1.75 / range * 0.9);
      EXPECT_NEAR(views[0].ego_z, range, 0.01);
    }
  }
}

TEST(Renderer, OcclusionIsMeasured) {
  // A car right behind another, both in the ego's lane: mostly hidden.
  Scenario s = single(ActorKind::Car, 15, 0);
  ActorSpec far = s.actors[0];
  far.id = "behind";
  far.ahead = 25;
  s.actors.push_back(far);
  Drive drive({s});
  Renderer r(drive.camera(), 640, 360, 3);
  std::vector<ObjectView> views;
  cv::Mat img;
  r.render(drive.frame(0), drive.road(), img, &views);
  ASSERT_EQ(views.size(), 2u);
  const ObjectView& near = views[0].ego_z < views[1].ego_z ? views[0] : views[1];
  const ObjectView& hidden = views[0].ego_z < views[1].ego_z ? views[1] : views[0];
  EXPECT_LT(near.occlusion, 0.02);
  EXPECT_GT(hidden.occlusion, 0.5);
}

TEST(Simulation, EgoTrajectoryIntegratesToThePlannedSpeedProfile) {
  const Scenario s = parse(R"({"duration": 40, "road": {"segments": [{"straight": 100},
      {"arc": {"radius": 80, "angle_deg": 60, "turn": "right"}}, {"straight": 500}]},
      "ego": {"speed": 8, "plan": [{"cruise": {"duration": 4}}, {"accelerate": {"to": 16, "rate": 2}},
      {"cruise": {"duration": 6}}, {"brake": {"to": 0, "rate": 4}}, {"stop": {"duration": 5}},
      {"accelerate": {"to": 10, "rate": 1.5}}]}})");
  Drive drive({s});
  // The plan's speed profile, integrated by hand: 4 s at 8, 4 s up to 16,
  // 6 s at 16, 4 s down to 0, 5 s stopped, then up to 10 at 1.5 m/s² and on.
  auto planned = [](double t) {
    double d = 0;
    const double phases[][3] = {{4, 8, 8}, {4, 8, 16}, {6, 16, 16}, {4, 16, 0}, {5, 0, 0}, {10.0 / 1.5, 0, 10}};
    for (auto& p : phases) {
      const double dt = std::min(t, p[0]);
      d += dt * (p[1] + (p[1] + (p[2] - p[1]) * dt / p[0])) / 2;
      t -= dt;
      if (t <= 0) return d;
    }
    return d + t * 10;
  };
  double integral = 0, path = 0;
  const FrameState* prev = nullptr;
  FrameState keep;
  for (long long n = 0; n < drive.frameCount(); n++) {
    const FrameState& f = drive.frame(n);
    if (prev) {
      integral += 0.5 * (prev->ego.speed + f.ego.speed) * (f.t - prev->t);
      path += std::hypot(f.ego.pose.x - prev->ego.pose.x, f.ego.pose.z - prev->ego.pose.z);
    }
    keep = f;
    prev = &keep;
  }
  const double want = planned(keep.t);
  EXPECT_NEAR(integral, want, 0.01 * want);
  EXPECT_NEAR(path, want, 0.01 * want);
  EXPECT_NEAR(keep.ego.distance, want, 0.01 * want);
  // The stop reads as standing still, exactly.
  EXPECT_EQ(drive.frame(20 * 30).ego.speed, 0.0);
}

TEST(Simulation, KittiPosesMatchTheEgoTrajectory) {
  const std::string dir = testing::TempDir();
  const std::string path = dir + "/ppd-gt-test.json";
  Scenario s = parse(R"({"duration": 12, "road": {"segments": [{"straight": 40},
      {"arc": {"radius": 50, "angle_deg": 45, "turn": "left"}}, {"straight": 300}]},
      "ego": {"speed": 10}})");
  s.camera.pitch_deg = 3.0;
  s.road.buildings = s.road.trees = false;
  Drive drive({s});
  Renderer r(drive.camera(), 160, 90, 1);
  std::vector<FrameState> frames;
  {
    GroundTruthWriter gt(path, drive, r.intrinsics(), r.mount());
    cv::Mat img;
    std::vector<ObjectView> views;
    for (long long n = 0; n < drive.frameCount(); n++) {
      const FrameState& f = drive.frame(n);
      r.render(f, drive.road(), img, &views);
      gt.addFrame(f, views);
      frames.push_back(f);
    }
    gt.finish(drive.events());
    EXPECT_TRUE(gt.ok());
  }
  std::ifstream poses(GroundTruthWriter::posesPath(path));
  std::ifstream json(path);
  std::stringstream ss;
  ss << json.rdbuf();
  const ppd::Json doc = ppd::Json::parse(ss.str());
  ASSERT_EQ(doc.find("frames")->size(), frames.size());
  for (const FrameState& f : frames) {
    double p[12];
    for (double& v : p) poses >> v;
    ASSERT_TRUE(poses.good());
    // Camera 0 is pitched: its z axis is forward and down. The camera moves
    // on a level plane, so its height in camera-0 coordinates is -z sin(pitch).
    const double pitch = 3.0 * M_PI / 180;
    const double fwd = p[11] * std::cos(pitch) + p[7] * -std::sin(pitch);
    EXPECT_NEAR(fwd, f.ego.pose.z, 1e-6);
    EXPECT_NEAR(p[3], f.ego.pose.x, 1e-6);
    // The rotation's yaw: a level camera turns about its y axis.
    const double yaw = std::atan2(p[2] * std::cos(pitch) - p[1] * std::sin(pitch), p[0]);
    EXPECT_NEAR(yaw, f.ego.pose.heading, 1e-6);
  }
  std::filesystem::remove(path);
  std::filesystem::remove(GroundTruthWriter::posesPath(path));
}

TEST(Drive, ChaptersJoinIntoOneContinuousDrive) {
  const std::vector<std::string> files = libraryScenarios({scenarioDir()});
  ASSERT_GE(files.size(), 10u);
  Drive drive = Drive::random(files, 11, 600);
  EXPECT_GE(drive.duration(), 600);
  EXPECT_GE(drive.chapters().size(), 20u);
  drive.setFps(5);  // the motion is what matters here, not the frames
  double prev_distance = -1;
  Pose2 prev;
  for (long long n = 0; n < drive.frameCount(); n++) {
    const FrameState& f = drive.frame(n);
    ASSERT_GE(f.ego.distance, prev_distance);
    if (n > 0) {
      // No jumps between chapters: the ego moves at most at its top speed.
      ASSERT_LT(std::hypot(f.ego.pose.x - prev.x, f.ego.pose.z - prev.z), 25.0 / 5) << "frame " << n;
    }
    prev_distance = f.ego.distance;
    prev = f.ego.pose;
  }
  EXPECT_GE(drive.events().size(), 12u);
}

// One test per library scenario: its labelled events are exactly the ones it
// is written to produce, for several seeds.
class LibraryScenario : public testing::TestWithParam<std::string> {};

TEST_P(LibraryScenario, LabelsExactlyItsIntendedEvents) {
  for (uint64_t seed = 1; seed <= 6; seed++) {
    const Scenario s = Scenario::load(GetParam(), seed);
    Drive drive({s});
    drive.frame(0);
    std::vector<std::string> got, want = s.intended_events;
    for (const LabelledEvent& e : drive.events()) got.push_back(e.type);
    std::sort(got.begin(), got.end());
    std::sort(want.begin(), want.end());
    EXPECT_EQ(got, want) << s.name << " seed " << seed;
    for (const LabelledEvent& e : drive.events()) {
      EXPECT_LT(e.t_start, e.t_end);
      EXPECT_GE(e.mean_speed, 0);
      if (e.type.rfind("sudden-stop", 0) == 0) {
        EXPECT_GE(e.peak_deceleration, 0.4 * 9.81);
        EXPECT_GT(e.stop_distance, 0);
        EXPECT_EQ(e.actors.empty(), e.type == "sudden-stop");  // it has no cause by definition
      }
    }
  }
}

// A chapter entered at another speed plays as its scenario does alone, after
// a lead-in that eases the ego to the scenario's speed: the same motion of
// every actor relative to the ego, the same events. (Starting the actors'
// clocks before the ego's had it drive through a stopped car.)
TEST_P(LibraryScenario, PlaysTheSameAfterAChapterAtAnotherSpeed) {
  Scenario prelude;  // 3 s at a walking pace on an empty road
  prelude.duration = 3;
  prelude.road.segments = {{300, 0}};
  prelude.ego.speed = 2;
  for (uint64_t seed = 1; seed <= 3; seed++) {
    const Scenario s = Scenario::load(GetParam(), seed);
    Drive alone({s});
    Drive chained({prelude, s});
    const long long lead_in = std::llround(std::abs(s.ego.speed - prelude.ego.speed) / 1.5 * 30 + 0.5);
    const long long first = std::llround(prelude.duration * 30);
    ASSERT_NEAR(double(chained.frameCount() - first - alone.frameCount()), double(lead_in), 1.0) << s.name;
    const long long skip = chained.frameCount() - alone.frameCount();
    EXPECT_NEAR(chained.chapterDuration(1), s.duration + double(skip - first) / 30, 1e-9);
    // A distance trigger may fire one simulation step (1/300 s) apart: the
    // positions along the road differ in their rounding.
    const double dv = 0.02, ds = 0.05;
    for (long long n = 0; n < alone.frameCount(); n += 7) {
      const FrameState a = alone.frame(n);
      const FrameState& c = chained.frame(skip + n);
      ASSERT_NEAR(c.ego.speed, a.ego.speed, dv) << s.name << " seed " << seed << " frame " << n;
      ASSERT_EQ(c.objects.size(), a.objects.size()) << s.name << " frame " << n;
      for (std::size_t k = 0; k < a.objects.size(); k++) {
        ASSERT_NEAR(c.objects[k].s - c.ego.s, a.objects[k].s - a.ego.s, ds) << s.name << " frame " << n;
        ASSERT_NEAR(c.objects[k].d - c.ego.d, a.objects[k].d - a.ego.d, ds) << s.name << " frame " << n;
      }
    }
    std::vector<std::string> got, want = s.intended_events;
    for (const LabelledEvent& e : chained.events()) got.push_back(e.type);
    std::sort(got.begin(), got.end());
    std::sort(want.begin(), want.end());
    EXPECT_EQ(got, want) << s.name << " seed " << seed;
  }
}

INSTANTIATE_TEST_SUITE_P(Library, LibraryScenario,
                         testing::ValuesIn(libraryScenarios({scenarioDir()})),
                         [](const testing::TestParamInfo<std::string>& info) {
                           std::string n = std::filesystem::path(info.param).stem().string();
                           std::replace(n.begin(), n.end(), '-', '_');
                           return n;
                         });
