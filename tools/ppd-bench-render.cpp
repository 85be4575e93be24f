// Benchmark: how fast the simulator renders, on one core, per library
// scenario and overall. Prints frames per second and the median frame time.
//
//   ppd-bench-render [--width 1280 --height 720 --frames 300 --dir scenarios]
#include "cpu_clock.hpp"
#include "ppd/sim/drive.hpp"
#include "ppd/sim/renderer.hpp"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  int width = 1280, height = 720, frames = 300;
  std::string dir = PPD_SCENARIO_SOURCE_DIR;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--width")) width = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--height")) height = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--frames")) frames = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--dir")) dir = argv[i + 1];
  }
  cv::setNumThreads(1);  // one core, as the target says
  std::vector<double> all;
  std::printf("ppd-bench-render: %dx%d, up to %d frames per scenario, 1 thread\n", width, height, frames);
  for (const std::string& file : ppd::sim::libraryScenarios({dir})) {
    ppd::sim::Drive drive({ppd::sim::Scenario::load(file, 1)});
    ppd::sim::RenderOptions opts;
    opts.noise_sigma = 1.0;
    ppd::sim::Renderer renderer(drive.camera(), width, height, 1, opts);
    cv::Mat img;
    std::vector<ppd::sim::ObjectView> views;
    std::vector<double> ms;
    const long long n = std::min<long long>(frames, drive.frameCount());
    for (long long f = 0; f < n; f++) {
      const double t0 = ppd::bench::threadCpuMs();
      renderer.render(drive.frame(f), drive.road(), img, &views);
      ms.push_back(ppd::bench::threadCpuMs() - t0);
    }
    double total = 0;
    for (double m : ms) total += m;
    std::sort(ms.begin(), ms.end());
    std::printf("  %-24s %6.1f fps  median %5.1f ms  worst %5.1f ms\n",
                std::filesystem::path(file).stem().c_str(), 1000.0 * double(ms.size()) / total,
                ms[ms.size() / 2], ms.back());
    all.insert(all.end(), ms.begin(), ms.end());
  }
  if (all.empty()) {
    std::fprintf(stderr, "ppd-bench-render: no scenarios in %s\n", dir.c_str());
    return 1;
  }
  double total = 0;
  for (double m : all) total += m;
  std::sort(all.begin(), all.end());
  std::printf("all scenarios: %.1f fps mean, median %.1f ms/frame (real time at 30 fps needs <= 33.3 ms)\n",
              1000.0 * double(all.size()) / total, all[all.size() / 2]);
  return 0;
}
