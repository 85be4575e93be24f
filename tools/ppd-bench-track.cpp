// ppd-bench-track: the tracker's cost per frame, greedy and Hungarian, then
// the whole tracking component (ground filters and visual trackers).
//
//   ppd-bench-track [FRAMES=10000] [OBJECTS=20] [IMAGE_FRAMES=200]
//
// OBJECTS road users (half pedestrians, half vehicles) wander over a
// 1280x720 frame at 25 fps, bouncing off its edges; each frame every one
// is detected with 3 % jitter (a tenth of them missed), each with a road
// position, plus two false alarms. One thread; the detections are made
// beforehand, so only the tracker is timed, in CPU time of the thread.
//
// Then IMAGE_FRAMES frames drawn with the road users on clutter (drawn
// beforehand too) through RoadUserTracker with an ego pose and road:
// "ekf" without pixels (ground filters, no visual tracking), "visual" with
// them (the tenth missed searched visually, every detection refreshing its
// model), and "visual, undetected frames" where the detector ran on every
// fifth frame only, so on the other four every track is searched.
#include "ppd/track/multi_object_tracker.hpp"
#include "ppd/track/road_user_tracker.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

using namespace ppd;

namespace {

// CPU time of this thread, µs: on a shared machine wall time also measures
// the other processes.
double threadMicros() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e6 + ts.tv_nsec * 1e-3;
}

struct Walker {
  double x, y, vx, vy, w, h;
  det::ObjectClass object_class;
};

// The frames' pictures: clutter, and each road user in two colours of its own.
std::vector<cv::Mat> drawFrames(const std::vector<std::vector<cv::Rect2f>>& truth, int frames) {
  cv::Mat small(720 / 8, 1280 / 8, CV_8UC3), clutter;
  cv::RNG rng(5);
  rng.fill(small, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(256));
  cv::resize(small, clutter, cv::Size(1280, 720), 0, 0, cv::INTER_NEAREST);
  std::vector<cv::Mat> out;
  for (int f = 0; f < frames && f < int(truth.size()); f++) {
    cv::Mat img = clutter.clone();
    for (std::size_t k = 0; k < truth[f].size(); k++) {
      const cv::Rect b = cv::Rect(truth[f][k]) & cv::Rect(0, 0, 1280, 720);
      const cv::Scalar top((37 * k) % 256, (91 * k + 60) % 256, 200), bottom(200, (53 * k) % 256, (71 * k + 30) % 256);
      img(b).setTo(bottom);
      img(cv::Rect(b.x, b.y, b.width, b.height / 2)).setTo(top);
    }
    out.push_back(img);
  }
  return out;
}

// `truth`: each frame's boxes of the road users, detected or not.
std::vector<std::vector<det::Detection>> makeFrames(int frames, int objects, std::vector<std::vector<cv::Rect2f>>& truth) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> n(0, 1);
  std::vector<Walker> walkers;
  for (int i = 0; i < objects; i++) {
    const bool person = i % 2 == 0;
    const double h = person ? 60 + 80 * u(rng) : 50 + 100 * u(rng);
    walkers.push_back({100 + 1000 * u(rng), 150 + 400 * u(rng), 60 * n(rng), 20 * n(rng), person ? 0.4 * h : 1.2 * h,
                       h, person ? det::ObjectClass::Pedestrian : det::ObjectClass::Vehicle});
  }
  std::vector<std::vector<det::Detection>> out(frames);
  truth.assign(frames, {});
  const double dt = 1 / 25.0;
  for (int f = 0; f < frames; f++) {
    auto& frame = out[f];
    for (std::size_t k = 0; k < walkers.size(); k++) {
      Walker& w = walkers[k];
      w.vx += 20 * n(rng) * dt;
      w.vy += 5 * n(rng) * dt;
      w.x += w.vx * dt;
      w.y += w.vy * dt;
      if (w.x < 0 || w.x + w.w > 1280) w.vx = -w.vx;
      if (w.y < 0 || w.y + w.h > 720) w.vy = -w.vy;
      truth[f].push_back(cv::Rect2f(float(w.x), float(w.y), float(w.w), float(w.h)));
      if (u(rng) < 0.1) continue;
      det::Detection d;
      const double j = 0.03 * w.h;
      d.box = cv::Rect2f(float(w.x + j * n(rng)), float(w.y + j * n(rng)), float(w.w + j * n(rng)),
                         float(w.h + j * n(rng)));
      d.object_class = w.object_class;
      d.score = float(0.7 + 0.3 * u(rng));
      d.has_ground = true;
      d.ground = {(w.x - 640) / 50, 3000 / w.h};  // a made-up road position, consistent over time
      frame.push_back(d);
    }
    for (int k = 0; k < 2; k++) {
      det::Detection fa;
      fa.box = cv::Rect2f(float(1200 * u(rng)), float(650 * u(rng)), 30, 70);
      fa.object_class = det::ObjectClass::Pedestrian;
      fa.score = float(0.5 + 0.5 * u(rng));
      frame.push_back(fa);
    }
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 10000;
  const int objects = argc > 2 ? std::atoi(argv[2]) : 20;
  const int image_frames = argc > 3 ? std::atoi(argv[3]) : 200;
  if (frames <= 0 || objects <= 0 || image_frames <= 0) {
    std::fprintf(stderr, "usage: ppd-bench-track [FRAMES=10000] [OBJECTS=20] [IMAGE_FRAMES=200]\n");
    return 2;
  }
  cv::setNumThreads(1);
  std::vector<std::vector<cv::Rect2f>> truth;
  const auto input = makeFrames(frames, objects, truth);
  for (track::AssignmentMethod method : {track::AssignmentMethod::Greedy, track::AssignmentMethod::Hungarian}) {
    track::TrackerParams p;
    p.method = method;
    track::MultiObjectTracker tracker(p);
    std::vector<double> us(frames);
    long reported = 0, tracks = 0;
    for (int f = 0; f < frames; f++) {
      const double t0 = threadMicros();
      reported += long(tracker.update(f / 25.0, input[f]).size());
      us[f] = threadMicros() - t0;
      tracks += long(tracker.tracks().size());
    }
    double total = 0;
    for (double v : us) total += v;
    // The 99th percentile rather than the worst: on a shared machine the
    // worst frame measures the scheduler.
    std::nth_element(us.begin(), us.begin() + frames * 99 / 100, us.end());
    std::printf("%-9s %.1f us per frame (99th percentile %.1f us), %.1f tracks held, %.1f reported, %d frames\n",
                method == track::AssignmentMethod::Greedy ? "greedy" : "hungarian", total / frames,
                us[frames * 99 / 100], double(tracks) / frames, double(reported) / frames, frames);
  }

  // The whole component on pictures.
  const std::vector<cv::Mat> pictures = drawFrames(truth, image_frames);
  const ppd::GroundPlane road(ppd::Intrinsics::fromHorizontalFov(1280, 720, 60), {1.4, 0.0});
  struct Mode {
    const char* name;
    bool pixels;
    int interval;
  };
  for (const Mode& m : {Mode{"ekf", false, 1}, Mode{"visual", true, 1}, Mode{"visual, undetected frames", true, 5}}) {
    track::RoadUserTracker tracker;
    const int n = int(pictures.size());
    std::vector<double> us(n);
    long held = 0;
    for (int f = 0; f < n; f++) {
      held += long(tracker.tracker().tracks().size());
      const track::EgoPose ego;  // standing: the made-up road positions are in its frame
      track::MatRegions regions(pictures[f]);
      const double t0 = threadMicros();
      tracker.update(f / 25.0, f % m.interval == 0 ? &input[f] : nullptr, m.pixels ? &regions : nullptr, &ego, &road);
      us[f] = threadMicros() - t0;
    }
    double total = 0;
    for (double v : us) total += v;
    const auto& st = tracker.visualStats();
    std::nth_element(us.begin(), us.begin() + n * 99 / 100, us.end());
    std::printf("%-26s %.1f us per frame (99th percentile %.1f us), %.1f visual searches a frame (%.0f %% found), "
                "%.1f models built a frame, %.1f tracks held, %d frames\n",
                m.name, total / n, us[n * 99 / 100], double(st.searches) / n,
                st.searches ? 100.0 * double(st.finds) / double(st.searches) : 0.0, double(st.models) / n,
                double(held) / n, n);
  }
  return 0;
}
