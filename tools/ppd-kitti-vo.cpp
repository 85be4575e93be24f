// ppd-kitti-vo: runs the visual odometry of lib/ over a KITTI image folder and
// writes KITTI-format poses; prints the per-frame cost (one thread).
//
//   ppd-kitti-vo SEQ_DIR [--height 1.65] [--out poses.txt] [--refine 8point|5point|planar] [--rejection planar3|5point]
//                [--stages 1]
// SEQ_DIR holds calib.txt and image_0/NNNNNN.png; frames are 10 Hz. --stages 1
// also prints the CPU time a frame of each odometry stage.
#include "cpu_clock.hpp"
#include "ppd/odometry/kitti.hpp"
#include "ppd/odometry/visual_odometry.hpp"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: ppd-kitti-vo SEQ_DIR [--height 1.65] [--out poses.txt]\n");
    return 2;
  }
  const std::string dir = argv[1];
  double height = 1.65, pitch_deg = 0;
  std::string out = "poses.txt";
  std::string refine = "5point";
  std::string rejection = "planar3";
  bool stages = false;
  for (int i = 2; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--height")) height = std::atof(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--pitch")) pitch_deg = std::atof(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--out")) out = argv[i + 1];
    else if (!std::strcmp(argv[i], "--refine")) refine = argv[i + 1];
    else if (!std::strcmp(argv[i], "--rejection")) rejection = argv[i + 1];
    else if (!std::strcmp(argv[i], "--stages")) stages = std::atoi(argv[i + 1]) != 0;
  }
  cv::setNumThreads(1);
  try {
    std::vector<std::string> images;
    for (const auto& e : std::filesystem::directory_iterator(dir + "/image_0"))
      if (e.path().extension() == ".png") images.push_back(e.path().string());
    std::sort(images.begin(), images.end());
    if (images.empty()) throw std::runtime_error("no images in " + dir + "/image_0");
    ppd::odo::OdometryParams p;
    p.intrinsics = ppd::odo::readKittiCalibration(dir + "/calib.txt");
    const cv::Mat first = cv::imread(images[0], cv::IMREAD_GRAYSCALE);
    p.intrinsics.width = first.cols;
    p.intrinsics.height = first.rows;
    p.mount.height = height;
    p.mount.pitch = pitch_deg * CV_PI / 180;
    p.refine = refine == "planar"   ? ppd::odo::OdometryParams::Refine::Planar
               : refine == "5point" ? ppd::odo::OdometryParams::Refine::FivePoint
                                    : ppd::odo::OdometryParams::Refine::EightPoint;
    p.rejection = rejection == "5point" ? ppd::odo::OdometryParams::Rejection::FivePoint
                                        : ppd::odo::OdometryParams::Rejection::Planar3Point;
    ppd::odo::VisualOdometry vo(p);
    ppd::StageProfile profile;
    if (stages) vo.setProfile(&profile);
    std::FILE* f = std::fopen(out.c_str(), "w");
    if (!f) throw std::runtime_error("cannot write " + out);
    std::vector<double> ms;
    int valid = 0, scaled = 0;
    for (const std::string& path : images) {
      const cv::Mat img = cv::imread(path, cv::IMREAD_GRAYSCALE);
      const double t0 = ppd::bench::threadCpuMs();
      const auto step = vo.process(img, 0.1);
      ms.push_back(ppd::bench::threadCpuMs() - t0);
      valid += step.valid;
      scaled += step.scale_measured;
      ppd::odo::writeKittiPose(f, vo.pose());
    }
    std::fclose(f);
    std::sort(ms.begin(), ms.end());
    std::printf("%zu frames: %d measured, %d with measured scale; per frame median %.1f ms, 90th %.1f ms\n",
                images.size(), valid, scaled, ms[ms.size() / 2], ms[ms.size() * 9 / 10]);
    std::printf("poses: %s\n", out.c_str());
    for (const ppd::StageProfile::Stage& st : profile.stages())
      std::printf("  %-52s %7.2f ms a frame\n", st.name.c_str(), st.thread_ms / double(images.size()));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ppd-kitti-vo: %s\n", e.what());
    return 1;
  }
  return 0;
}
