// ppd-eval-odometry: the KITTI devkit metric of an estimated trajectory.
//
//   ppd-eval-odometry TRUTH.txt ESTIMATE.txt [--lengths 5,10,25,50,100]
#include "ppd/odometry/kitti.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: ppd-eval-odometry TRUTH.txt ESTIMATE.txt [--lengths 5,10,25,50,100]\n");
    return 2;
  }
  std::vector<double> lengths = {5, 10, 25, 50, 100};
  for (int i = 3; i + 1 < argc; i += 2)
    if (!std::strcmp(argv[i], "--lengths")) {
      lengths.clear();
      std::stringstream ss(argv[i + 1]);
      for (std::string v; std::getline(ss, v, ',');) lengths.push_back(std::stod(v));
    }
  try {
    const auto truth = ppd::odo::readKittiPoses(argv[1]);
    const auto est = ppd::odo::readKittiPoses(argv[2]);
    if (truth.size() != est.size())
      std::fprintf(stderr, "note: %zu ground-truth and %zu estimated poses; using the first %zu\n", truth.size(),
                   est.size(), std::min(truth.size(), est.size()));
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
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ppd-eval-odometry: %s\n", e.what());
    return 1;
  }
  return 0;
}
