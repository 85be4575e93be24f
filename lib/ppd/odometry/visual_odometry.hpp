// Monocular visual odometry (paper section 4.1): features and matching,
// outlier rejection with the planar 3-point RANSAC, relative pose by the
// normalised 8-point algorithm on the inliers, metric scale from the known
// camera height (kernel density of the triangulated road points' heights),
// and accumulation into the camera's trajectory.
#pragma once

#include "ppd/profile.hpp"

#include "ppd/camera.hpp"
#include "ppd/odometry/features.hpp"
#include "ppd/odometry/planar.hpp"
#include "ppd/odometry/road_shift.hpp"
#include "ppd/odometry/self_calibration.hpp"
#include "ppd/odometry/static_mask.hpp"

#include <opencv2/core.hpp>

#include <vector>

namespace ppd::odo {

struct OdometryParams {
  Intrinsics intrinsics;
  CameraMount mount;
  FeatureParams features;
  double ransac_threshold_px = 1.5;  // Sampson distance of an inlier of the general (5-point) model
  // Of the planar model. The model ignores roll and bumps, so a looser
  // threshold keeps more of a real car's inliers (KITTI 00 @100 m: 0.0221
  // deg/m at 1.5 px, 0.0172 at 4.5 px) but lets in points of vehicles moving
  // along the road (rendered drive end point: 0.44 % at 1.5 px, 1.39 % at 4.5).
  double planar_threshold_px = 1.5;
  double stationary_flow_px = 0.12;  // median match displacement below this: standing still
  int min_matches = 20;
  int min_ground_points = 8;
  double ground_half_width = 2.5;  // m either side of the camera where the road is sampled
  double max_speed = 60.0;  // m/s: faster estimates are rejected
  // The relative pose from the inliers: the paper's normalised 8-point, the
  // planar model refined by least squares, or the 5-point essential matrix.
  enum class Refine { EightPoint, Planar, FivePoint };
  Refine refine = Refine::FivePoint;  // measured best on KITTI 00 (docs in the tool)
  // Outlier rejection: the paper's planar 3-point RANSAC, or OpenCV's general
  // 5-point (findEssentialMat + recoverPose), kept as the measured baseline.
  enum class Rejection { Planar3Point, FivePoint };
  Rejection rejection = Rejection::Planar3Point;
  // The step's length from the road's dense shift in a bird's-eye view
  // (road_shift.hpp), the triangulated road points when that fails.
  bool scale_from_road_view = true;
  double lowest_road_row = 0;  // px: the lowest image row showing road (0: found from the video)
  int trusted_ground_points = 12;  // triangulated road points that outvote the view
  // How many measured steps the mount's pitch is worth against the pitch
  // learnt from the direction of travel: a dashcam's is rarely known, and a
  // confident wrong prior read the first second of a drive 20 % slow.
  double mount_pitch_weight = 0.1;
  // The camera learnt from the video (self_calibration.hpp), for a camera
  // nobody calibrated: `intrinsics` and `mount` are then the starting
  // point, and the odometry moves to what the video says as it learns it.
  // Which of the focal length and the height: a given one stays as given.
  bool self_calibrate_focal = false;
  bool self_calibrate_height = false;
  SelfCalibrationParams self_calibration;
  // How fast the camera may move towards the estimate: the change it makes
  // to the speed, m/s², and at most this fraction a second. A jump would be
  // a sudden acceleration that never happened.
  double camera_change_accel = 0.4;
  double camera_change_rate = 0.1;
};

struct OdometryStep {
  bool valid = false;       // the motion was measured (else predicted)
  bool stationary = false;  // standing still (no motion applied)
  bool scale_measured = false;
  int matches = 0, inliers = 0, ground_points = 0;
  double distance = 0;  // metres moved in this step
  // Of that, metres along the camera's forward axis (negative: backwards). A
  // car moves along its heading, so this is its advance; a coded video's
  // jitter at a standstill goes every way, and mostly cancels here.
  double advance = 0;
  double yaw = 0;       // rad turned in this step, positive right
  double pitch = 0;     // rad of pitch change between the frames
  bool scale_from_road_view = true;  // the length came from the road's dense shift
  double road_response = 0;           // its phase correlation peak
};

class VisualOdometry {
 public:
  explicit VisualOdometry(const OdometryParams& params);
  // Each stage's CPU time goes to `profile` from now on (null: none).
  void setProfile(StageProfile* profile) { profile_ = profile; }

  // The next frame (8-bit grey, the calibrated size); `dt` seconds since the last.
  OdometryStep process(const cv::Mat& gray, double dt);

  // Pose of the current camera in the first camera's coordinates (KITTI style:
  // x right, y down, z forward), 3x4 [R|t].
  const cv::Matx34d& pose() const { return pose_; }
  const OdometryParams& params() const { return p_; }
  // The image regions that do not move with the scene, learnt so far.
  const StaticRegionMask& staticMask() const { return static_mask_; }
  // The last step's inlier correspondences (previous and current pixels) and
  // which of them were taken as road, for tools that show what was measured.
  const std::vector<cv::Point2f>& inliersPrevious() const { return p1_; }
  const std::vector<cv::Point2f>& inliersCurrent() const { return p2_; }
  const std::vector<int>& roadInliers() const { return road_; }
  const RoadShiftEstimator& roadView() const { return road_shift_; }
  // The lowest image row that shows the road (above a bonnet).
  double lowestRoadRow() const;
  // The camera's pitch to the road learnt so far (rad, positive down); the
  // mount's until the car has moved.
  double roadPitch() const { return road_pitch_; }
  // Whether that pitch has stopped moving: it moved less than
  // kSettledPitchChange over the last kSettleSteps moving steps. Until then
  // the steps' lengths drift with it (at the far road a degree is 10-30 %
  // of a step's length): on a freeway clip the first dozen directions of
  // travel read 1.4 degrees, the next ones 2.7.
  bool roadPitchSettled() const { return road_pitch_settled_; }
  // What the video says of the camera so far (whether or not it is followed).
  CameraEstimate cameraEstimate() const { return self_calibration_.estimate(); }
  // The camera the odometry works with now: the given one, or the one it
  // is moving to from the estimate. params() holds the same.
  const Intrinsics& intrinsics() const { return p_.intrinsics; }
  const CameraMount& mount() const { return p_.mount; }
  void reset();
  // A gap in the video (a lost connection, a long drop): the next frame is
  // not compared with the last one; the trajectory goes on from the current
  // pose, and the learnt road pitch and last speed are kept.
  void breakChain() { have_prev_ = false; }

 private:
  bool estimate(double dt, OdometryStep& step, cv::Matx33d& R, cv::Vec3d& t);
  bool applyScale(double dt, OdometryStep& step, const cv::Matx33d& R, cv::Vec3d& t);
  // Keeps the correspondences whose flag is set, in order, in place.
  void keepInliers(const uint8_t* inlier);
  double fitGroundScale(const cv::Matx33d& R, const cv::Vec3d& t_unit, double metres) const;
  void updateRoadPitch(const cv::Vec3d& t_unit, double dt);
  // Moves the working camera towards the self-calibration's estimate.
  void followCameraEstimate(double dt);
  double groundHeight(const cv::Matx33d& R, const cv::Vec3d& t_unit, int& count, double half_width);

  OdometryParams p_;
  FeatureExtractor extractor_;
  FeatureSet prev_, cur_;
  bool have_prev_ = false;
  std::vector<Match> matches_;
  std::vector<cv::Point2d> n1_, n2_;
  std::vector<cv::Point2f> p1_, p2_;
  cv::Mat prev_gray_, cur_gray_;
  // Lucas-Kanade's one-level "pyramids" of the two frames (the image with a
  // border and its Scharr derivatives): a frame's serves two steps, as the
  // later frame and then as the earlier one. The buffers stay; the flags say
  // whether they hold the frame's.
  std::vector<cv::Mat> prev_pyr_, cur_pyr_;
  bool prev_pyr_built_ = false, cur_pyr_built_ = false;
  StaticRegionMask static_mask_;
  RoadShiftEstimator road_shift_;
  SelfCalibration self_calibration_;
  OdometryParams initial_;  // the camera as given, for reset()
  FixedBottomEdge bottom_edge_;
  std::vector<int> road_;  // indices of the correspondences taken as road
  std::vector<double> near_flow_;  // scratch: the flow of the matches on the near road
  std::vector<uint8_t> lk_status_;
  std::vector<float> lk_error_;
  cv::Matx34d pose_;
  double last_speed_ = 0;  // m/s, for frames whose scale cannot be measured
  uint64_t frames_ = 0;
  StageProfile* profile_ = nullptr;
  // The camera's pitch to the road, learnt from the direction of travel
  // (the mount's value is a prior: dashcams are rarely mounted level).
  static constexpr double kRoadPitchTimeConstant = 5.0;  // s
  double road_pitch_ = 0, road_pitch_weight_ = 0;
  static constexpr int kSettleSteps = 8;
  static constexpr double kSettledPitchChange = 0.1 * 3.14159265358979 / 180;  // rad
  int settle_steps_ = 0;
  double settle_ref_pitch_ = 0;
  bool road_pitch_settled_ = false;
  // Self-calibrating: the lane lines' horizon sets the pitch, not the travel.
  bool pitch_from_lanes_ = false;
  static constexpr double kLanePitchRate = 0.01;  // rad/s the pitch may move towards it
};

}  // namespace ppd::odo
