// How far an estimated ego trajectory is from the truth, beyond the KITTI
// segment metric: absolute trajectory error, end-point error, and the speed
// error a driving diary's "mean speed" inherits. Both trajectories start at
// the same pose; nothing is aligned or rescaled (metric scale is the point).
#pragma once

#include "ppd/odometry/kitti.hpp"

#include <string>
#include <vector>

namespace ppd::odo {

struct EgoSample {
  double x = 0, z = 0;  // m, ground-plane position (right, forward)
  double speed = 0;     // m/s
  bool valid = true;    // the estimate was measured (truth: always)
};

struct TrajectoryComparison {
  int frames = 0;
  double distance = 0;        // m driven (truth)
  double ate_rms = 0;         // m, RMS position error over all frames
  double endpoint_error = 0;  // m, at the last frame
  int moving = 0;             // frames with truth speed above the moving threshold and a valid estimate
  double speed_rms = 0;       // RMS of (estimate - truth) / truth over those frames (fraction)
  double speed_mean = 0;      // mean of the same (fraction): the bias
  int stopped = 0;            // frames with the truth standing still
  double stopped_max = 0;     // m/s: the largest estimated speed on those
  int stopped_over = 0;       // stopped frames read above `stopped_tolerance`
};

TrajectoryComparison compareTrajectories(const std::vector<EgoSample>& truth, const std::vector<EgoSample>& estimate,
                                         double moving_speed = 1.0, double stopped_speed = 0.01,
                                         double stopped_tolerance = 0.1);

// Ground-plane positions and speeds (by differences, `dt` apart) of KITTI poses.
std::vector<EgoSample> egoSamplesFromPoses(const std::vector<KittiPose>& poses, double dt);
// The ego of every frame of a simulator ground-truth file (ppd-sim's drive.json).
std::vector<EgoSample> readSimulatorTruth(const std::string& path);
// The ego_motion of every line of a ppdmetadump JSON-lines file (frames without one are invalid).
std::vector<EgoSample> readEgoMotionLines(const std::string& path);

}  // namespace ppd::odo
