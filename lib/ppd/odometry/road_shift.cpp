#include "ppd/odometry/road_shift.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace ppd::odo {

RoadShiftEstimator::RoadShiftEstimator(const RoadShiftParams& p) : p_(p) {
  cv::createHanningWindow(window_, cv::Size(p_.cols, p_.rows), CV_32F);
}

void RoadShiftEstimator::buildMaps(const Intrinsics& k, double height, double road_pitch, const cv::Matx33d& R,
                                   double nearest, cv::Mat& mx, cv::Mat& my) const {
  // Row i of the view is the road nearest + i * forward_step ahead, column j
  // is (j - cols/2) * lateral_step to the right; a road point g = (X, h, Z)
  // in the road-aligned frame is R^T Rpitch g in the camera that sees it.
  mx.create(p_.rows, p_.cols, CV_32F);
  my.create(p_.rows, p_.cols, CV_32F);
  const double sp = std::sin(road_pitch), cp = std::cos(road_pitch);
  const cv::Matx33d Rt = R.t();
  // Along a row only X changes: the row's point at X = 0 plus X times R^T's
  // first column (not a matrix product a pixel: 0.4 ms of a 720p frame).
  const cv::Vec3d across(Rt(0, 0), Rt(1, 0), Rt(2, 0));
  for (int i = 0; i < p_.rows; i++) {
    const double Z = nearest + i * p_.forward_step;
    float* px = mx.ptr<float>(p_.rows - 1 - i);  // far rows at the top, as in the image
    float* py = my.ptr<float>(p_.rows - 1 - i);
    const cv::Vec3d row = Rt * cv::Vec3d(0, height * cp - Z * sp, height * sp + Z * cp);
    for (int j = 0; j < p_.cols; j++) {
      const double X = (j - 0.5 * p_.cols) * p_.lateral_step;
      const cv::Vec3d c = row + X * across;
      if (c[2] <= 0.1) {
        px[j] = py[j] = -1;
        continue;
      }
      px[j] = float(k.fx * c[0] / c[2] + k.cx);
      py[j] = float(k.fy * c[1] / c[2] + k.cy);
    }
  }
}

RoadShift RoadShiftEstimator::measure(const cv::Mat& prev, const cv::Mat& cur, const Intrinsics& k, double height,
                                      double road_pitch, const cv::Matx33d& R, double lowest_row,
                                      double max_forward) {
  RoadShift out;
  // The span of road: from the lowest row showing road (or `nearest`) for
  // the view's length, but not up to the horizon, where a metre is a pixel.
  const double horizon = k.cy - k.fy * std::tan(road_pitch);
  const double below = std::min(lowest_row, double(k.height - 1)) - horizon;
  if (below <= p_.min_rows_below_horizon) return out;
  // Nowhere outside the picture: its black would be an edge that does not
  // move, a peak at no shift (the first steps of a clip read 40 % slow).
  const double half_width = 0.5 * p_.cols * p_.lateral_step;
  const double inside = k.fx * half_width / std::max(1.0, std::min(k.cx, k.width - k.cx) - 2);
  const double nearest = std::max({p_.nearest, k.fy * height / below, inside});
  const double farthest_allowed = k.fy * height / p_.min_rows_below_horizon;
  const double length = p_.rows * p_.forward_step;
  if (nearest + 0.5 * length > farthest_allowed) return out;
  out.attempted = true;
  out.nearest = nearest;
  out.farthest = nearest + length;

  buildMaps(k, height, road_pitch, cv::Matx33d::eye(), nearest, map_x_, map_y_);
  cv::remap(cur, cur_view_, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  buildMaps(k, height, road_pitch, R, nearest, map_x_, map_y_);
  cv::remap(prev, prev_view_, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  prev_view_.convertTo(prev_f_, CV_32F);
  cur_view_.convertTo(cur_f_, CV_32F);
  double response = 0;
  const cv::Point2d shift = cv::phaseCorrelate(prev_f_, cur_f_, window_, &response);
  out.response = response;
  // Far rows are at the top: the road coming closer moves down the view.
  out.forward = shift.y * p_.forward_step;
  out.lateral = -shift.x * p_.lateral_step;
  out.valid = response >= p_.min_response && out.forward > -0.1 * max_forward && out.forward < max_forward;
  return out;
}

}  // namespace ppd::odo
