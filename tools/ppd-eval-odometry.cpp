// ppd-eval-odometry: how good an estimated ego trajectory is.
//
//   ppd-eval-odometry TRUTH.txt ESTIMATE.txt [--lengths 5,10,25,50,100] [--dt 0.1]
//       KITTI poses: the KITTI devkit metric (translation % and rotation deg/m
//       over path lengths), then absolute trajectory error and speed error
//       (speeds by differences of poses `dt` seconds apart).
//   ppd-eval-odometry --sim DRIVE.json METAS.jsonl
//       a simulated drive (ppdsimsrc ground-truth=, or ppd-sim) against the
//       ego_motion lines ppdmetadump wrote for it: speed error while moving,
//       speed read while stopped, absolute trajectory and end-point error.
#include "ppd/odometry/kitti.hpp"
#include "ppd/odometry/trajectory_metrics.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>

namespace {

void printComparison(const ppd::odo::TrajectoryComparison& c) {
  std::printf("frames %d, driven %.1f m\n", c.frames, c.distance);
  std::printf("absolute trajectory error %.2f m RMS; end point %.2f m (%.2f %% of the distance)\n", c.ate_rms,
              c.endpoint_error, c.distance > 0 ? 100 * c.endpoint_error / c.distance : 0.0);
  if (c.moving)
    std::printf("speed error %.2f %% RMS (bias %+.2f %%) over %d moving frames\n", 100 * c.speed_rms,
                100 * c.speed_mean, c.moving);
  if (c.stopped)
    std::printf("stopped: %d frames, largest speed read %.3f m/s, %d above 0.1 m/s\n", c.stopped, c.stopped_max,
                c.stopped_over);
}

int usage() {
  std::fprintf(stderr,
               "usage: ppd-eval-odometry TRUTH.txt ESTIMATE.txt [--lengths 5,10,25,50,100] [--dt 0.1]\n"
               "       ppd-eval-odometry --sim DRIVE.json METAS.jsonl\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) return usage();
  try {
    if (!std::strcmp(argv[1], "--sim")) {
      if (argc != 4) return usage();
      printComparison(
          ppd::odo::compareTrajectories(ppd::odo::readSimulatorTruth(argv[2]), ppd::odo::readEgoMotionLines(argv[3])));
      return 0;
    }
    std::vector<double> lengths = {5, 10, 25, 50, 100};
    double dt = 0.1;
    for (int i = 3; i < argc; i += 2) {
      if (i + 1 >= argc) return usage();
      if (!std::strcmp(argv[i], "--lengths")) {
        lengths.clear();
        std::stringstream ss(argv[i + 1]);
        for (std::string v; std::getline(ss, v, ',');) lengths.push_back(std::stod(v));
      } else if (!std::strcmp(argv[i], "--dt")) {
        dt = std::stod(argv[i + 1]);
      } else {
        return usage();
      }
    }
    auto truth = ppd::odo::readKittiPoses(argv[1]);
    auto est = ppd::odo::readKittiPoses(argv[2]);
    if (truth.size() != est.size()) {
      std::fprintf(stderr, "note: %zu ground-truth and %zu estimated poses; using the first %zu\n", truth.size(),
                   est.size(), std::min(truth.size(), est.size()));
      truth.resize(std::min(truth.size(), est.size()));
      est.resize(truth.size());
    }
    std::printf("%8s %10s %12s %9s\n", "length", "trans %", "rot deg/m", "segments");
    double t = 0, r = 0;
    int n = 0;
    for (const auto& e : ppd::odo::kittiErrors(truth, est, lengths)) {
      std::printf("%8.0f %10.2f %12.4f %9d\n", e.length, 100 * e.translation, e.rotation * 180 / M_PI, e.segments);
      t += e.translation;
      r += e.rotation;
      n++;
    }
    if (n) std::printf("%8s %10.2f %12.4f\n", "mean", 100 * t / n, r / n * 180 / M_PI);
    printComparison(ppd::odo::compareTrajectories(ppd::odo::egoSamplesFromPoses(truth, dt),
                                                  ppd::odo::egoSamplesFromPoses(est, dt)));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ppd-eval-odometry: %s\n", e.what());
    return 1;
  }
  return 0;
}
