// The ego motion of a rendered drive, frame by frame, beside the drive's truth.
#pragma once

#include "ppd/odometry/ego_motion.hpp"
#include "ppd/odometry/trajectory_metrics.hpp"
#include "ppd/sim/drive.hpp"
#include "ppd/sim/renderer.hpp"

#include <opencv2/imgproc.hpp>

#include <vector>

namespace ppd::test {

struct RenderedRun {
  std::vector<ppd::odo::EgoSample> truth, estimate;  // one a frame, from the first frame's pose
};

// The renderer the odometry tests use, with sensor noise and a wobbling
// exposure; the drive goes to 15 fps. 960x540 at 15 fps costs a quarter of
// the simulator's default 1280x720 at 30 fps, and is as accurate (1.1 % /
// 0.13 % measured there).
inline ppd::sim::Renderer testRenderer(ppd::sim::Drive& drive) {
  drive.setFps(15);
  ppd::sim::RenderOptions ro;
  ro.noise_sigma = 2.0;
  ro.exposure_wobble = 0.03;
  return ppd::sim::Renderer(drive.camera(), 960, 540, 4, ro);
}

// Renders every frame of `drive` with `renderer` and gives it, in grey, to `ego`.
inline RenderedRun runOnRenderedDrive(ppd::sim::Drive& drive, ppd::sim::Renderer& renderer,
                                      ppd::odo::EgoMotionEstimator& ego) {
  RenderedRun run;
  cv::Mat bgr, gray;
  const ppd::sim::Pose2 start = drive.frame(0).ego.pose;
  for (long long n = 0; n < drive.frameCount(); n++) {
    const ppd::sim::FrameState& f = drive.frame(n);
    renderer.render(f, drive.road(), bgr);
    cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
    const ppd::odo::EgoMotion m = ego.process(gray, 1.0 / drive.fps());
    run.truth.push_back({f.ego.pose.x - start.x, f.ego.pose.z - start.z, f.ego.speed, true});
    run.estimate.push_back({m.x, m.z, m.speed, m.step.valid});
  }
  return run;
}

}  // namespace ppd::test
