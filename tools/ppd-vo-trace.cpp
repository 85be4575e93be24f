// ppd-vo-trace: runs the ego-motion estimator of lib/ over a video file and
// prints what it measured on every frame, as CSV, for finding out why a
// clip's speed is wrong (matches, inliers, road points, the stationary and
// scale decisions, the raw step and the filtered speed).
//
//   ppd-vo-trace VIDEO [--fx PX] [--hfov DEG] [--height M] [--pitch DEG] [--fps N]
//                [--draw FRAME --out PNG] [--video-range 1] [--self-calibrate 1] [--stages 1]
//
// --stages 1 prints at the end, on standard error, the CPU time a frame of
// each odometry stage (features, matching, sub-pixel, RANSAC, scale).
//
// --video-range 1 squeezes the luma into 16-235, as a decoder's I420 gives it
// to ppdodometry (OpenCV's grey is full range).
//
// --self-calibrate 1 learns the focal length and the height from the video
// (what ppdodometry does without a calibration) and prints the estimate at
// the end, on standard error.
//
// --draw writes frame FRAME with its inlier flow (green), the points taken as
// road (red) and the static mask (blue) to PNG.
// Without --fx the camera is the element's default (60 degree field of view).
// VIDEO may be a gst-launch description ending in appsink, to see frames as
// the element gets them, e.g.
//   "filesrc location=clip.mp4 ! decodebin ! videoconvert ! video/x-raw,format=GRAY8 ! appsink"
#include "ppd/odometry/ego_motion.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <cmath>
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
  int draw = -1, fast = 15;
  double bottom = 0, road_view = 1;
  bool video_range = false, self_calibrate = false, stages = false;
  ppd::StageProfile profile;
  int frames = 0;
  std::string out = "trace.png";
  for (int i = 2; i + 1 < argc; i += 2) {
    const double v = std::atof(argv[i + 1]);
    if (!std::strcmp(argv[i], "--fx")) fx = v;
    else if (!std::strcmp(argv[i], "--hfov")) hfov = v;
    else if (!std::strcmp(argv[i], "--height")) height = v;
    else if (!std::strcmp(argv[i], "--pitch")) pitch_deg = v;
    else if (!std::strcmp(argv[i], "--fps")) fps = v;
    else if (!std::strcmp(argv[i], "--draw")) draw = int(v);
    else if (!std::strcmp(argv[i], "--fast")) fast = int(v);
    else if (!std::strcmp(argv[i], "--bottom")) bottom = v;
    else if (!std::strcmp(argv[i], "--road-view")) road_view = v;
    else if (!std::strcmp(argv[i], "--video-range")) video_range = v != 0;
    else if (!std::strcmp(argv[i], "--self-calibrate")) self_calibrate = v != 0;
    else if (!std::strcmp(argv[i], "--stages")) stages = v != 0;
    else if (!std::strcmp(argv[i], "--out")) out = argv[i + 1];
    else {
      std::fprintf(stderr, "ppd-vo-trace: unknown option %s\n", argv[i]);
      return 2;
    }
  }
  // A gst-launch description ending in appsink (with "!") goes through
  // GStreamer, as the element's input does; anything else through FFmpeg.
  const std::string source = argv[1];
  cv::VideoCapture cap(source, source.find('!') != std::string::npos ? cv::CAP_GSTREAMER : cv::CAP_ANY);
  if (!cap.isOpened()) {
    std::fprintf(stderr, "ppd-vo-trace: cannot open %s\n", argv[1]);
    return 1;
  }
  if (!(fps > 0)) fps = cap.get(cv::CAP_PROP_FPS);
  if (!(fps > 0)) fps = 30;
  cv::Mat frame, gray;
  std::unique_ptr<ppd::odo::EgoMotionEstimator> ego;
  std::printf("frame,t,valid,stationary,scale,matches,inliers,ground,road,response,step_kmh,advance_kmh,speed_kmh,road_pitch_deg,lowest_row,camera_fx,camera_fx_sigma,camera_height\n");
  for (int n = 0; cap.read(frame); n++) {
    if (frame.channels() == 1) frame.copyTo(gray);
    else cv::cvtColor(frame, gray, cv::COLOR_BGR2GRAY);
    // As the element sees a decoder's I420: luma in 16-235.
    if (video_range) gray.convertTo(gray, CV_8U, 219.0 / 255, 16);
    if (!ego) {
      ppd::odo::OdometryParams p;
      p.intrinsics = fx > 0 ? ppd::Intrinsics{fx, fx, 0.5 * gray.cols, 0.5 * gray.rows, gray.cols, gray.rows}
                            : ppd::Intrinsics::fromHorizontalFov(gray.cols, gray.rows, hfov);
      p.mount.height = height;
      p.mount.pitch = pitch_deg * CV_PI / 180;
      p.features.fast_threshold = fast;
      p.lowest_road_row = bottom;
      p.scale_from_road_view = road_view != 0;
      p.self_calibrate_focal = self_calibrate && !(fx > 0);
      p.self_calibrate_height = self_calibrate;
      ego = std::make_unique<ppd::odo::EgoMotionEstimator>(p);
      if (stages) ego->setProfile(&profile);
    }
    const ppd::odo::EgoMotion e = ego->process(gray, 1.0 / fps);
    frames++;
    const ppd::odo::OdometryStep& s = e.step;
    const ppd::odo::CameraEstimate c = ego->odometry().cameraEstimate();
    std::printf("%d,%.3f,%d,%d,%d,%d,%d,%d,%d,%.3f,%.1f,%.1f,%.1f,%.2f,%.0f,%.1f,%.3f,%.3f\n", n, n / fps, s.valid,
                s.stationary, s.scale_measured, s.matches, s.inliers, s.ground_points, s.scale_from_road_view,
                s.road_response, s.distance * fps * 3.6, s.advance * fps * 3.6, e.speed * 3.6,
                e.road_pitch * 180 / CV_PI, ego->odometry().lowestRoadRow(), c.intrinsics.fx, c.focal_sigma,
                c.mount.height);
    if (n == draw) {
      const ppd::odo::VisualOdometry& vo = ego->odometry();
      const cv::Mat mask = vo.staticMask().cells();
      cv::Mat big;
      cv::resize(mask, big, frame.size(), 0, 0, cv::INTER_NEAREST);
      frame.setTo(cv::Scalar(255, 0, 0), big);
      const auto &a = vo.inliersPrevious(), &b = vo.inliersCurrent();
      for (std::size_t i = 0; i < a.size(); i++) cv::line(frame, a[i], b[i], cv::Scalar(0, 255, 0), 1);
      for (int i : vo.roadInliers()) cv::circle(frame, b[std::size_t(i)], 4, cv::Scalar(0, 0, 255), 2);
      cv::imwrite(out, frame);
      if (!vo.roadView().currentView().empty()) cv::imwrite(out + ".view.png", vo.roadView().currentView());
    }
  }
  if (ego && self_calibrate) {
    const ppd::odo::CameraEstimate c = ego->odometry().cameraEstimate();
    std::fprintf(stderr,
                 "camera: fx %.1f px (+-%.1f %%, %s, %.1f deg turned over %d views), height %.3f m (+-%.3f, %s, %d lane "
                 "views), pitch %.2f deg (+-%.2f, horizon row %.1f, %s)\n",
                 c.intrinsics.fx, 100 * c.focal_sigma, c.focal_measured ? "measured" : "prior",
                 c.turned * 180 / CV_PI, c.turning_views, c.mount.height, c.height_sigma,
                 c.height_measured ? "measured" : "prior", c.lane_views, c.mount.pitch * 180 / CV_PI,
                 c.pitch_sigma * 180 / CV_PI, c.horizon_row, c.horizon_from_lanes ? "lane lines" : "travel");
  }
  if (stages && frames > 0) {
    double sum = 0;
    for (const ppd::StageProfile::Stage& st : profile.stages()) sum += st.thread_ms;
    double process = 0;
    for (const ppd::StageProfile::Stage& st : profile.stages()) process += st.process_ms;
    std::fprintf(stderr, "odometry stages over %d frames, CPU ms a frame: this thread (share), the process (with OpenCV's workers)\n", frames);
    for (const ppd::StageProfile::Stage& st : profile.stages())
      std::fprintf(stderr, "  %-52s %7.2f (%4.1f %%) %7.2f\n", st.name.c_str(), st.thread_ms / frames,
                   100 * st.thread_ms / sum, st.process_ms / frames);
    std::fprintf(stderr, "  %-52s %7.2f          %7.2f\n", "all", sum / frames, process / frames);
  }
  return 0;
}
