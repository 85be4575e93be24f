// ppd-calibrate-ground: the image->road homography from points measured on
// the road, for cameras whose height and pitch are not known well (or a road
// that is not level with the car). ppdodometry ground-calibration= reads the
// file it writes.
//
//   ppd-calibrate-ground POINTS.txt WIDTH HEIGHT [--out ground.yaml]
//
// POINTS.txt: one pair a line, "u v X Z": a pixel of a WIDTH x HEIGHT frame
// and the road point seen there, X metres to the right of the camera and Z
// metres ahead of it (tape-measure the corners of a lane marking or of a
// parking bay). '#' starts a comment. Four pairs at least, spread over the
// road; more average out measuring errors. Prints the RMS error on the road
// and each pair's own error, so a mistyped pair shows.
#include "ppd/camera.hpp"
#include "ppd/odometry/kitti.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: ppd-calibrate-ground POINTS.txt WIDTH HEIGHT [--out ground.yaml]\n");
    return 2;
  }
  std::string out = "ground.yaml";
  for (int i = 4; i + 1 < argc; i += 2)
    if (!std::strcmp(argv[i], "--out")) out = argv[i + 1];
  try {
    const cv::Size size(std::atoi(argv[2]), std::atoi(argv[3]));
    if (size.width <= 0 || size.height <= 0) throw std::runtime_error("WIDTH and HEIGHT must be positive");
    std::ifstream in(argv[1]);
    if (!in) throw std::runtime_error(std::string("cannot read ") + argv[1]);
    std::vector<cv::Point2d> pixels, ground;
    int line_no = 0;
    for (std::string line; std::getline(in, line);) {
      line_no++;
      line = line.substr(0, line.find('#'));
      std::istringstream ss(line);
      double u, v, X, Z;
      if (!(ss >> u)) continue;  // blank or comment
      std::string rest;
      if (!(ss >> v >> X >> Z) || (ss >> rest))
        throw std::runtime_error(std::string(argv[1]) + ":" + std::to_string(line_no) + ": expected \"u v X Z\"");
      if (u < 0 || v < 0 || u >= size.width || v >= size.height)
        throw std::runtime_error(std::string(argv[1]) + ":" + std::to_string(line_no) + ": pixel outside the frame");
      pixels.emplace_back(u, v);
      ground.emplace_back(X, Z);
    }
    double rms = 0;
    const ppd::GroundPlane plane = ppd::GroundPlane::fromCorrespondences(pixels, ground, &rms);
    std::printf("%zu pairs, RMS error on the road %.3f m\n", pixels.size(), rms);
    for (std::size_t i = 0; i < pixels.size(); i++) {
      const auto g = plane.imageToGround(pixels[i]);
      std::printf("  (%7.1f, %7.1f) -> (%7.2f, %7.2f) m, measured (%7.2f, %7.2f): %.3f m\n", pixels[i].x,
                  pixels[i].y, g->x, g->y, ground[i].x, ground[i].y, std::hypot(g->x - ground[i].x, g->y - ground[i].y));
    }
    std::printf("horizon at row %.1f (image centre column)\n", plane.horizonRow(0.5 * size.width));
    ppd::odo::writeGroundCalibration(out, {plane.imageToGroundMatrix(), size}, rms, int(pixels.size()));
    std::printf("written: %s (ppdodometry ground-calibration=%s)\n", out.c_str(), out.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ppd-calibrate-ground: %s\n", e.what());
    return 1;
  }
  return 0;
}
