// ppd-vo-trace: runs the ego-motion estimator of lib/ over a video file and
// prints what it measured on every frame, as CSV, for finding out why a
// clip's speed is wrong (matches, inliers, road points, the stationary and
// scale decisions, the raw step and the filtered speed).
//
//   ppd-vo-trace VIDEO [--fx PX] [--hfov DEG] [--height M] [--pitch DEG] [--fps N]
//
// Without --fx the camera is the element's default (60 degree field of view).
#include "ppd/odometry/ego_motion.hpp"

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: ppd-vo-trace VIDEO [--fx PX] [--hfov DEG] [--height M] [--pitch DEG] [--fps N]\n");
    return 2;
  }
  double fx = 0, hfov = 60, height = 1.4, pitch_deg = 0, fps = 0;
  for (int i = 2; i + 1 < argc; i += 2) {
    const double v = std::atof(argv[i + 1]);
    if (!std::strcmp(argv[i], "--fx")) fx = v;
    else if (!std::strcmp(argv[i], "--hfov")) hfov = v;
    else if (!std::strcmp(argv[i], "--height")) height = v;
    else if (!std::strcmp(argv[i], "--pitch")) pitch_deg = v;
    else if (!std::strcmp(argv[i], "--fps")) fps = v;
    else {
      std::fprintf(stderr, "ppd-vo-trace: unknown option %s\n", argv[i]);
      return 2;
    }
  }
  cv::VideoCapture cap(argv[1]);
  if (!cap.isOpened()) {
    std::fprintf(stderr, "ppd-vo-trace: cannot open %s\n", argv[1]);
    return 1;
  }
  if (!(fps > 0)) fps = cap.get(cv::CAP_PROP_FPS);
  if (!(fps > 0)) fps = 30;
  cv::Mat frame, gray;
  std::unique_ptr<ppd::odo::EgoMotionEstimator> ego;
  std::printf("frame,t,valid,stationary,scale,matches,inliers,ground,step_kmh,advance_kmh,speed_kmh,road_pitch_deg\n");
  for (int n = 0; cap.read(frame); n++) {
    cv::cvtColor(frame, gray, cv::COLOR_BGR2GRAY);
    if (!ego) {
      ppd::odo::OdometryParams p;
      p.intrinsics = fx > 0 ? ppd::Intrinsics{fx, fx, 0.5 * gray.cols, 0.5 * gray.rows, gray.cols, gray.rows}
                            : ppd::Intrinsics::fromHorizontalFov(gray.cols, gray.rows, hfov);
      p.mount.height = height;
      p.mount.pitch = pitch_deg * CV_PI / 180;
      ego = std::make_unique<ppd::odo::EgoMotionEstimator>(p);
    }
    const ppd::odo::EgoMotion e = ego->process(gray, 1.0 / fps);
    const ppd::odo::OdometryStep& s = e.step;
    std::printf("%d,%.3f,%d,%d,%d,%d,%d,%d,%.1f,%.1f,%.1f,%.2f\n", n, n / fps, s.valid, s.stationary,
                s.scale_measured, s.matches, s.inliers, s.ground_points, s.distance * fps * 3.6,
                s.advance * fps * 3.6, e.speed * 3.6, e.road_pitch * 180 / CV_PI);
  }
  return 0;
}
