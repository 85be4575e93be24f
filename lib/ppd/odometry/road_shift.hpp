// The road's own motion under the car, measured densely: the road in front
// is resampled into a bird's-eye view in metres (rotation between the frames
// taken out with the odometry's R), and the shift between two consecutive
// views is found by phase correlation. Every pixel counts, so a smooth
// freeway's lane dashes, joints and stains give the step length where corner
// features give none: at 90 km/h on concrete the feature matcher found no
// road point at all (what it took for road was the bonnet).
//
// The view's scale comes from the camera height and focal length, so the
// step is as metric as they are (a step is proportional to fy * height).
#pragma once

#include "ppd/camera.hpp"

#include <opencv2/core.hpp>

namespace ppd::odo {

struct RoadShiftParams {
  int cols = 128, rows = 256;     // the view's size (powers of two for the DFT)
  double lateral_step = 0.05;     // m a column: 6.4 m across, the ego's lane and its lines
  double forward_step = 0.08;     // m a row: 20.5 m along the road
  double nearest = 4.0;           // m: the view starts no nearer than this
  double min_rows_below_horizon = 12;  // px: the view ends before the road is this close to the horizon
  // Phase correlation peak below this: no measurement. A road in view peaks
  // at 0.6-0.99 (KITTI, freeway clips); 0.09-0.16 was a bonnet's zero shift
  // drowning a smooth road's.
  double min_response = 0.45;
};

struct RoadShift {
  bool attempted = false;  // enough road was in view to try
  bool valid = false;
  double forward = 0;   // m the car advanced (the road came this much closer)
  double lateral = 0;   // m the car moved right
  double response = 0;  // phase correlation peak, 0..1
  double nearest = 0, farthest = 0;  // m, the span of road used
};

class RoadShiftEstimator {
 public:
  explicit RoadShiftEstimator(const RoadShiftParams& p = RoadShiftParams());
  const RoadShiftParams& params() const { return p_; }
  // The current frame's view from the last measure(): row 0 farthest, the
  // camera's column in the middle.
  const cv::Mat& currentView() const { return cur_view_; }

  // The road's shift from `prev` to `cur` (8-bit grey, the intrinsics' size).
  // `R` is the camera's rotation between them (X_cur = R X_prev + t);
  // `road_pitch` the camera's pitch to the road (rad, positive down);
  // `lowest_row` the lowest image row that still shows the road (above a
  // bonnet); `max_forward` the largest plausible step, m.
  RoadShift measure(const cv::Mat& prev, const cv::Mat& cur, const Intrinsics& k, double height, double road_pitch,
                    const cv::Matx33d& R, double lowest_row, double max_forward);

 private:
  void buildMaps(const Intrinsics& k, double height, double road_pitch, const cv::Matx33d& R, double nearest,
                 cv::Mat& mx, cv::Mat& my) const;
  RoadShiftParams p_;
  cv::Mat map_x_, map_y_, prev_view_, cur_view_, prev_f_, cur_f_, window_;
};

}  // namespace ppd::odo
