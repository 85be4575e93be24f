// ppd-bench-track: the tracker's cost per frame, greedy and Hungarian.
//
//   ppd-bench-track [FRAMES=10000] [OBJECTS=20]
//
// OBJECTS road users (half pedestrians, half vehicles) wander over a
// 1280x720 frame at 25 fps, bouncing off its edges; each frame every one
// is detected with 3 % jitter (a tenth of them missed), each with a road
// position, plus two false alarms. One thread; the detections are made
// beforehand, so only the tracker is timed.
#include "ppd/track/multi_object_tracker.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

using namespace ppd;

namespace {

struct Walker {
  double x, y, vx, vy, w, h;
  det::ObjectClass object_class;
};

std::vector<std::vector<det::Detection>> makeFrames(int frames, int objects) {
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
  const double dt = 1 / 25.0;
  for (auto& frame : out) {
    for (Walker& w : walkers) {
      w.vx += 20 * n(rng) * dt;
      w.vy += 5 * n(rng) * dt;
      w.x += w.vx * dt;
      w.y += w.vy * dt;
      if (w.x < 0 || w.x + w.w > 1280) w.vx = -w.vx;
      if (w.y < 0 || w.y + w.h > 720) w.vy = -w.vy;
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
  if (frames <= 0 || objects <= 0) {
    std::fprintf(stderr, "usage: ppd-bench-track [FRAMES=10000] [OBJECTS=20]\n");
    return 2;
  }
  const auto input = makeFrames(frames, objects);
  for (track::AssignmentMethod method : {track::AssignmentMethod::Greedy, track::AssignmentMethod::Hungarian}) {
    track::TrackerParams p;
    p.method = method;
    track::MultiObjectTracker tracker(p);
    std::vector<double> us(frames);
    long reported = 0, tracks = 0;
    for (int f = 0; f < frames; f++) {
      const auto t0 = std::chrono::steady_clock::now();
      reported += long(tracker.update(f / 25.0, input[f]).size());
      us[f] = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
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
  return 0;
}
