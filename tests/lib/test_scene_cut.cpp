// The scene-cut detector: no cut in real driving (the five dashcam clips and
// KITTI 00, also with a sudden exposure change), exactly one at the join of
// two real clips spliced together or of a cut to a zoomed replay; and what
// the events recogniser does at a cut.
#include "ppd/events/recogniser.hpp"
#include "ppd/eval/sim_input.hpp"
#include "ppd/odometry/scene_cut.hpp"

#include "test_paths.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

using ppd::odo::SceneCut;
using ppd::odo::SceneCutDetector;
using ppd::test::sharedData;

namespace {

struct Clip {
  std::string name;
  std::vector<cv::Mat> frames;  // 8-bit grey
};

const char* const kDashcam[] = {"solidWhiteRight", "test_video", "udacity-project-cut",
                                "udacity-project-small1", "udacity-project-small2"};

std::string dashcamPath(const std::string& name) { return sharedData() + "/dashcam/" + name + ".mp4"; }
std::string kittiDir() { return sharedData() + "/kitti-odometry/00/image_0"; }

bool haveData() {
  for (const char* n : kDashcam)
    if (!std::filesystem::exists(dashcamPath(n))) return false;
  return std::filesystem::exists(kittiDir() + "/000000.png");
}

std::vector<cv::Mat> decode(const std::string& path) {
  std::vector<cv::Mat> out;
  cv::VideoCapture cap(path);
  cv::Mat bgr;
  while (cap.read(bgr)) {
    cv::Mat g;
    cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
    out.push_back(g);
  }
  return out;
}

// Decoded once for the whole suite: the five clips, then KITTI 00.
const std::vector<Clip>& realClips() {
  static const std::vector<Clip> clips = [] {
    std::vector<Clip> c;
    for (const char* n : kDashcam) c.push_back({n, decode(dashcamPath(n))});
    Clip k{"kitti-00", {}};
    for (int i = 0;; i++) {
      char name[32];
      std::snprintf(name, sizeof name, "/%06d.png", i);
      cv::Mat f = cv::imread(kittiDir() + name, cv::IMREAD_GRAYSCALE);
      if (f.empty()) break;
      k.frames.push_back(f);
    }
    c.push_back(k);
    return c;
  }();
  return clips;
}

#define REQUIRE_REAL_DATA()                                                              \
  do {                                                                                   \
    if (!haveData())                                                                     \
      GTEST_SKIP() << "the dashcam clips or KITTI 00 frames are not under PPD_SHARED_DATA=" \
                   << sharedData() << " (../shared/data beside the checkout)";           \
    for (const Clip& c : realClips()) ASSERT_GT(c.frames.size(), 30u) << c.name << " did not decode"; \
  } while (0)

// The decision margin over every real case the tests above DecisionMargin
// ran (scores of frames that are no cut against those at a join): it
// reports it.
struct Margin {
  double largest_non_cut = 0;   // score of a frame that is no cut
  double smallest_cut = 1e300;  // score at a join
  std::string non_cut_at, cut_at;
  void add(bool is_cut, double score, const std::string& what) {
    if (is_cut && score < smallest_cut) {
      smallest_cut = score;
      cut_at = what;
    } else if (!is_cut && score > largest_non_cut) {
      largest_non_cut = score;
      non_cut_at = what;
    }
  }
} margin, dashcam_margin;  // every case; those of the 25 fps dashcam clips alone

// Runs the detector over `n` frames given by `frame(i)`; the indices of the
// frames it calls cuts. `join` (or -1): the frame after which the picture
// really jumps, whose score goes into the margin as a cut.
std::vector<int> cutsOf(int n, const std::function<cv::Mat(int)>& frame, const std::string& what,
                        int join = -1, int* decided = nullptr) {
  SceneCutDetector d;
  std::vector<int> cuts;
  int decisions = 0;
  for (int i = 0; i < n; i++) {
    const SceneCut r = d.push(frame(i));
    if (r.cut) cuts.push_back(i);
    decisions += r.decided;
    const std::string at = i == join ? what : what + " frame " + std::to_string(i);
    margin.add(i == join, r.score, at);
    if (what.find("kitti") == std::string::npos) dashcam_margin.add(i == join, r.score, at);
  }
  if (decided) *decided = decisions;
  return cuts;
}

std::string list(const std::vector<int>& v) {
  std::string s;
  for (int i : v) s += (s.empty() ? "" : ", ") + std::to_string(i);
  return "{" + s + "}";
}

// A 2x zoom on the centre, at the frame's size: a cut to a zoomed replay.
cv::Mat zoomed(const cv::Mat& f) {
  cv::Mat z;
  cv::resize(f(cv::Rect(f.cols / 4, f.rows / 4, f.cols / 2, f.rows / 2)), z, f.size(), 0, 0,
             cv::INTER_LINEAR);
  return z;
}

}  // namespace

TEST(SceneCut, NoCutInRealDriving) {
  REQUIRE_REAL_DATA();
  for (const Clip& c : realClips()) {
    int decided = 0;
    const auto cuts = cutsOf(int(c.frames.size()), [&](int i) { return c.frames[std::size_t(i)]; },
                             c.name, -1, &decided);
    EXPECT_TRUE(cuts.empty()) << c.name << ": cuts at frames " << list(cuts);
    // Every frame after the first few is decided: the test sees the decision.
    EXPECT_GE(decided, int(c.frames.size()) - 1 - ppd::odo::SceneCutParams().min_history) << c.name;
  }
}

TEST(SceneCut, ExposureStepIsNoCut) {
  REQUIRE_REAL_DATA();
  // Into a tunnel (half the light) and out into the sun (1.8 times, the sky
  // clipping white), from the middle of each clip on.
  for (double gain : {0.5, 1.8}) {
    for (const Clip& c : realClips()) {
      const int n = int(c.frames.size()), step = n / 2;
      const auto cuts = cutsOf(n, [&](int i) {
        if (i < step) return c.frames[std::size_t(i)];
        cv::Mat out;
        c.frames[std::size_t(i)].convertTo(out, CV_8U, gain);
        return out;
      }, c.name + " x" + std::to_string(gain));
      EXPECT_TRUE(cuts.empty()) << c.name << " with its brightness x" << gain << " from frame "
                                << step << ": cuts at " << list(cuts);
    }
  }
}

TEST(SceneCut, DroppedFramesAreNoCutAndACutAcrossThemIsOne) {
  REQUIRE_REAL_DATA();
  // 60 % of the frames kept at random, each given its time since the last
  // one kept: the picture moves further over a longer step.
  cv::RNG rng(11);
  for (const Clip& c : realClips()) {
    std::vector<int> kept;
    for (int i = 0; i < int(c.frames.size()); i++)
      if (i == 0 || rng.uniform(0, 10) < 6) kept.push_back(i);
    for (bool with_zoom : {false, true}) {
      const int join = int(kept.size()) / 2;
      SceneCutDetector d;
      std::vector<int> cuts;
      for (int k = 0; k < int(kept.size()); k++) {
        const cv::Mat& f = c.frames[std::size_t(kept[std::size_t(k)])];
        const double dt = k == 0 ? 0 : (kept[std::size_t(k)] - kept[std::size_t(k) - 1]) / 25.0;
        const SceneCut r = d.push(with_zoom && k >= join ? zoomed(f) : f, dt);
        if (r.cut) cuts.push_back(k);
        const std::string what = c.name + (with_zoom ? " cut to its zoom" : "") + ", 60 % of the frames";
        margin.add(with_zoom && k == join, r.score, with_zoom && k == join ? what : what + " frame " + std::to_string(k));
      }
      EXPECT_EQ(cuts, with_zoom ? std::vector<int>{join} : std::vector<int>{})
          << c.name << (with_zoom ? " zoomed from kept frame " + std::to_string(join) : "")
          << ", 60 % of its frames: cuts at " << list(cuts);
    }
  }
}

TEST(SceneCut, SplicedClipsCutOnceAtTheJoin) {
  REQUIRE_REAL_DATA();
  const auto& clips = realClips();
  for (const Clip& a : clips) {
    for (const Clip& b : clips) {
      if (&a == &b) continue;
      // As an editor would: the second clip scaled to the first one's size.
      const int na = int(a.frames.size()), n = na + int(b.frames.size());
      const auto cuts = cutsOf(n, [&](int i) {
        if (i < na) return a.frames[std::size_t(i)];
        cv::Mat f = b.frames[std::size_t(i - na)];
        if (f.size() != a.frames[0].size()) cv::resize(f, f, a.frames[0].size(), 0, 0, cv::INTER_AREA);
        return f;
      }, a.name + " then " + b.name, na);
      EXPECT_EQ(cuts, std::vector<int>{na}) << a.name << " (" << na << " frames) then " << b.name
                                            << ": cuts at " << list(cuts);
    }
  }
}

TEST(SceneCut, CutToZoomedReplayOnce) {
  REQUIRE_REAL_DATA();
  for (const Clip& c : realClips()) {
    const int n = int(c.frames.size()), join = n / 2;
    const auto cuts = cutsOf(n, [&](int i) {
      return i < join ? c.frames[std::size_t(i)] : zoomed(c.frames[std::size_t(i)]);
    }, c.name + " cut to its zoom", join);
    EXPECT_EQ(cuts, std::vector<int>{join}) << c.name << " zoomed from frame " << join
                                            << ": cuts at " << list(cuts);
  }
}

// Run after the real-data tests above (gtest keeps the file's order).
TEST(SceneCut, DecisionMargin) {
  REQUIRE_REAL_DATA();
  if (margin.smallest_cut == 1e300 || margin.non_cut_at.empty())
    GTEST_SKIP() << "run with the other SceneCut tests: it reports their margin";
  const double threshold = ppd::odo::SceneCutParams().ratio;
  std::printf("scene-cut margin: largest non-cut score %.2f (%s), smallest cut score %.2f (%s), "
              "threshold %.2f\n",
              margin.largest_non_cut, margin.non_cut_at.c_str(), margin.smallest_cut,
              margin.cut_at.c_str(), threshold);
  std::printf("on the dashcam clips alone: largest non-cut score %.2f (%s), smallest cut score %.2f (%s)\n",
              dashcam_margin.largest_non_cut, dashcam_margin.non_cut_at.c_str(), dashcam_margin.smallest_cut,
              dashcam_margin.cut_at.c_str());
  RecordProperty("largest_non_cut", std::to_string(margin.largest_non_cut));
  RecordProperty("smallest_cut", std::to_string(margin.smallest_cut));
  EXPECT_LT(margin.largest_non_cut, threshold);
  EXPECT_GT(margin.smallest_cut, threshold);
}

TEST(SceneCut, CostPerFrame) {
  REQUIRE_REAL_DATA();
  const Clip& c = realClips()[1];  // test_video: 1280x720
  ASSERT_EQ(c.frames[0].size(), cv::Size(1280, 720));
  SceneCutDetector d;
  int n = 0, cuts = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int rep = 0; rep < 5; rep++)  // each repetition starts with a jump back: a cut
    for (const cv::Mat& f : c.frames) {
      cuts += d.push(f).cut;
      n++;
    }
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / n;
  std::printf("scene-cut detector: %.3f ms per 1280x720 frame\n", ms);
  RecordProperty("ms_per_frame", std::to_string(ms));
  EXPECT_EQ(cuts, 4);
#if !defined(__SANITIZE_ADDRESS__)
  EXPECT_LT(ms, 2.0);  // 0.2-0.3 ms measured on a loaded 2-core machine
#endif
}

// Without the shared data: synthetic pictures.

namespace {

// A smooth random texture, `w` x `h`, from seed.
cv::Mat texture(int w, int h, int seed) {
  cv::Mat noise(h / 40, w / 40, CV_8UC1);
  cv::RNG rng{uint64_t(seed)};
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  cv::Mat big;
  cv::resize(noise, big, cv::Size(w, h), 0, 0, cv::INTER_CUBIC);
  return big;
}

}  // namespace

TEST(SceneCut, PanningTextureThenAnotherScene) {
  // A texture panning 4 px a frame (of 640), then another texture panning.
  const cv::Mat a = texture(800, 360, 1), b = texture(800, 360, 2);
  SceneCutDetector d;
  std::vector<int> cuts;
  for (int i = 0; i < 60; i++) {
    const cv::Mat& src = i < 30 ? a : b;
    const SceneCut r = d.push(src(cv::Rect(4 * (i % 30), 0, 640, 360)));
    if (r.cut) cuts.push_back(i);
  }
  EXPECT_EQ(cuts, std::vector<int>{30});
}

TEST(SceneCut, StartsAgainOnAnotherSizeAndAfterReset) {
  const cv::Mat a = texture(640, 360, 3), b = texture(320, 240, 4), c = texture(640, 360, 5);
  SceneCutDetector d;
  for (int i = 0; i < 10; i++) EXPECT_FALSE(d.push(a).cut);
  const SceneCut other = d.push(b);  // another size: another stream, no comparison
  EXPECT_FALSE(other.cut);
  EXPECT_FALSE(other.decided);
  EXPECT_EQ(d.frames(), 1);
  for (int i = 0; i < 10; i++) d.push(b);
  d.reset();
  EXPECT_FALSE(d.push(c).decided);  // after a reset the next picture is a first
}

TEST(SceneCut, StillAndBlankPictures) {
  // A still picture with sensor noise: the floor keeps its tiny distances
  // from making the noise look like cuts.
  const cv::Mat base = texture(640, 360, 6);
  SceneCutDetector d;
  cv::RNG rng(7);
  for (int i = 0; i < 40; i++) {
    cv::Mat noise(base.size(), CV_16SC1);
    rng.fill(noise, cv::RNG::NORMAL, 0, 2);
    cv::Mat f;
    cv::add(base, noise, f, cv::noArray(), CV_8U);
    EXPECT_FALSE(d.push(f).cut) << "frame " << i;
  }
  // Blank frames (a covered lens) compare as the same; the picture coming
  // back after them is a jump.
  const cv::Mat black(360, 640, CV_8UC1, cv::Scalar(0));
  const SceneCut to_black = d.push(black);
  EXPECT_TRUE(to_black.cut);
  for (int i = 0; i < 10; i++) EXPECT_FALSE(d.push(black).cut);
  EXPECT_TRUE(d.push(base).cut);
}

TEST(SceneCut, RejectsOtherImages) {
  SceneCutDetector d;
  EXPECT_THROW(d.push(cv::Mat()), std::invalid_argument);
  EXPECT_THROW(d.push(cv::Mat(100, 100, CV_8UC3)), std::invalid_argument);
  EXPECT_THROW(d.push(cv::Mat(100, 100, CV_32FC1)), std::invalid_argument);
}

// What a cut means to the events recogniser (ppdevents calls cut() at a
// ppd-gap whose reason is a scene cut): an event going on ends at the last
// frame before it, nothing after it continues or overlaps one before, and
// ids go on.
TEST(SceneCut, RecogniserEndsWhatIsGoingOnAtACut) {
  namespace ev = ppd::ev;
  const ev::Model model = ev::Model::load(ppd::test::sourceRoot() + "/models/events-default.json");
  int checked = 0;
  for (const char* s : {"sudden-stop-vehicle", "long-stopping", "overtaken", "sudden-acceleration"}) {
    const ev::ObservedClip c =
        ev::observeScenario(ppd::test::sourceRoot() + "/scenarios/" + s + ".json", 1, ev::NoiseModel(), 10);
    // Without a cut: the events of the drive.
    ev::Recogniser whole(model);
    std::vector<ev::Detection> all;
    for (const ev::FrameObs& f : c.frames)
      for (ev::Detection& d : whole.push(f)) all.push_back(d);
    for (ev::Detection& d : whole.finish()) all.push_back(d);
    all = ev::latestReports(all);
    // A cut in the middle of the longest one.
    const ev::Detection* longest = nullptr;
    for (const ev::Detection& d : all)
      if (!longest || d.end - d.start > longest->end - longest->start) longest = &d;
    if (!longest || longest->end - longest->start < 0.5) continue;
    const double at = 0.5 * (longest->start + longest->end);

    ev::Recogniser r(model);
    std::vector<ev::Detection> got;
    double last_before = 0, first_after = 0;
    bool cut = false;
    for (const ev::FrameObs& f : c.frames) {
      if (!cut && f.t > at) {
        for (ev::Detection& d : r.cut()) got.push_back(d);
        cut = true;
        first_after = f.t;
      }
      if (!cut) last_before = f.t;
      for (ev::Detection& d : r.push(f)) got.push_back(d);
    }
    for (ev::Detection& d : r.finish()) got.push_back(d);
    got = ev::latestReports(got);
    ASSERT_TRUE(cut) << s;
    uint64_t max_before = 0, min_after = UINT64_MAX;
    for (const ev::Detection& d : got) {
      EXPECT_TRUE(d.end <= last_before || d.start >= first_after)
          << s << ": " << d.event << " " << d.id << " from " << d.start << " s to " << d.end
          << " s spans the cut between " << last_before << " s and " << first_after << " s";
      EXPECT_LT(d.start, d.end) << s << ": " << d.event;
      if (d.end <= last_before) max_before = std::max(max_before, d.id);
      else min_after = std::min(min_after, d.id);
    }
    if (min_after != UINT64_MAX) {
      EXPECT_GT(min_after, max_before) << s << ": ids start again after the cut";
    }
    checked++;
  }
  // At least one of the drives has an event long enough to cut in two.
  EXPECT_GT(checked, 0);
}
