// KITTI odometry files and the KITTI devkit's error metric: for every 10th
// frame as a start and each path length L, the relative pose error between
// estimate and ground truth over L metres of ground-truth path; translation
// error as a fraction of L, rotation error in radians per metre.
#pragma once

#include "ppd/camera.hpp"
#include "ppd/odometry/self_calibration.hpp"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace ppd::odo {

using KittiPose = cv::Matx44d;

// One 3x4 row-major pose per line; throws std::runtime_error on a bad file.
std::vector<KittiPose> readKittiPoses(const std::string& path);
void writeKittiPose(std::FILE* f, const cv::Matx34d& pose);
// The P0 line of a KITTI calib.txt as intrinsics (width and height unset).
Intrinsics readKittiCalibration(const std::string& path);
// A camera calibration: a KITTI calib.txt, or an OpenCV YAML/XML/JSON file with
// `camera_matrix` (3x3, as cv::calibrateCamera writes it) or `fx`, `fy`, `cx`,
// `cy`, and optionally `image_width`, `image_height` (0 when absent). Throws
// std::runtime_error with the reason.
Intrinsics readCalibration(const std::string& path);

// The same, with the camera's mount where the file has it: `camera_height`
// (m) and `camera_pitch_deg` (positive down), as writeCameraCalibration
// writes them. Absent: height 0, pitch NaN.
struct CameraCalibration {
  Intrinsics intrinsics;
  double camera_height = 0;
  double camera_pitch = NAN;  // rad
};
CameraCalibration readCameraCalibration(const std::string& path);
// A self-calibrated camera as an OpenCV YAML calibration that
// readCameraCalibration (ppdodometry's `calibration`) reads back, with each
// figure's uncertainty and source beside it. Throws std::runtime_error.
void writeCameraCalibration(const std::string& path, const CameraEstimate& camera);

// A measured road: the image->ground homography ppd-calibrate-ground
// estimates, for frames of `size`. OpenCV YAML/XML/JSON with
// `image_to_ground` (3x3), `image_width`, `image_height`. Throws
// std::runtime_error with the reason.
struct GroundCalibration {
  cv::Matx33d image_to_ground = cv::Matx33d::eye();
  cv::Size size;
};
GroundCalibration readGroundCalibration(const std::string& path);
void writeGroundCalibration(const std::string& path, const GroundCalibration& c, double rms_m, int points);

struct SegmentError {
  double length = 0;       // m
  double translation = 0;  // mean error / length (fraction)
  double rotation = 0;     // mean error / length (rad/m)
  int segments = 0;
};

// Errors per length (only lengths with at least one segment are returned).
std::vector<SegmentError> kittiErrors(const std::vector<KittiPose>& truth,
                                      const std::vector<KittiPose>& estimate,
                                      const std::vector<double>& lengths, int step = 10);

}  // namespace ppd::odo
