// ppd-bench-events: what the event recogniser costs per frame. A random
// drive from the scenario library (noise model on), at 30 fps, each frame
// padded to `--tracks` tracks with parked and passing cars, through the
// online Recogniser with the bundled model; prints the mean and the worst
// milliseconds per frame on one thread.
//
//   ppd-bench-events --duration 600 --tracks 20
#include "ppd/events/recogniser.hpp"
#include "ppd/eval/sim_input.hpp"
#include "ppd/sim/scenario.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

using namespace ppd;
using namespace ppd::ev;

int main(int argc, char** argv) {
  std::string model_path = std::string(PPD_MODEL_SOURCE_DIR) + "/events-default.json";
  double duration = 600, fps = 30;
  int tracks = 20;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--model") model_path = argv[i + 1];
    else if (a == "--duration") duration = std::atof(argv[i + 1]);
    else if (a == "--tracks") tracks = std::atoi(argv[i + 1]);
    else if (a == "--fps") fps = std::atof(argv[i + 1]);
    else {
      std::fprintf(stderr, "usage: ppd-bench-events [--model FILE] [--duration S] [--tracks N] [--fps HZ]\n");
      return 2;
    }
  }
  const Model model = Model::load(model_path);
  sim::Drive drive = sim::Drive::random(sim::libraryScenarios({PPD_SCENARIO_SOURCE_DIR}), 7, duration);
  drive.setFps(fps);
  ObservedClip clip = observe(drive, NoiseModel(), 7, "bench");
  // Extra tracks: cars parked along the kerbs and cars in the other lane, so
  // that every frame has `tracks` of them, ids renewed as they go by.
  sim::Random rng(3);
  for (FrameObs& f : clip.frames) {
    int k = 0;
    while (int(f.tracks.size()) < tracks) {
      TrackObs t;
      const double phase = std::fmod(f.t * 3 + k * 7.3, 60.0);
      t.id = 100000 + uint64_t(k) * 1000 + uint64_t((f.t * 3 + k * 7.3) / 60.0);
      t.cls = k % 5 == 4 ? ObjectClass::Pedestrian : ObjectClass::Vehicle;
      t.x = (k % 2 ? -1 : 1) * (4.5 + 0.5 * (k % 3)) + 0.1 * (rng.uniform(0, 1) - 0.5);
      t.z = 62.0 - phase;
      t.vx = 0;
      t.vz = -f.speed - (k % 3 == 0 ? 10 : 0);
      f.tracks.push_back(t);
      k++;
    }
  }
  Recogniser r(model);
  double total = 0, worst = 0;
  int events = 0;
  for (const FrameObs& f : clip.frames) {
    const auto t0 = std::chrono::steady_clock::now();
    events += int(r.push(f).size());
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    total += ms;
    worst = std::max(worst, ms);
  }
  events += int(r.finish().size());
  std::printf("ppd-bench-events: %zu frames (%.0f s at %.0f fps), %d tracks a frame, %d events: "
              "%.4f ms per frame on average, %.3f ms at worst\n",
              clip.frames.size(), duration, fps, tracks, events, total / double(clip.frames.size()), worst);
  return 0;
}
