// Image regions whose content does not move with the scene: a car's bonnet,
// black borders, a burned-in timestamp or logo, dirt on the windscreen. Their
// features match with zero flow in every frame, which reads as points at
// infinity to the epipolar models and as a road that does not come closer to
// the scale step: a dashcam with its bonnet in view then seemed to stand still
// every other frame. The mask is learnt from the odometry's own matches, on
// frames where the rest of the image moves, in cells of a coarse grid.
#pragma once

#include <opencv2/core.hpp>

#include <vector>

namespace ppd::odo {

struct StaticMaskParams {
  int cell = 16;                 // px, the grid's cell size
  double still_flow_px = 0.35;   // a match moving less is still
  double moving_flow_px = 2.0;   // the scene moves: the 80th percentile of the flow is above this
  double still_fraction = 0.7;   // a cell whose matches were still this often is static
  double min_observations = 6;   // matches (decayed) a cell needs before it is judged
  double memory_frames = 150;    // decay time constant of a cell's counts, frames of a moving scene
};

class StaticRegionMask {
 public:
  explicit StaticRegionMask(const StaticMaskParams& params = StaticMaskParams()) : p_(params) {}

  // One frame's correspondences, previous -> current positions, in an image of
  // `size`. Learns only while the scene moves (a car standing still sees
  // everything still). Returns whether it learnt from this frame.
  bool update(cv::Size size, const std::vector<cv::Point2f>& prev, const std::vector<cv::Point2f>& cur);
  bool isStatic(cv::Point2f p) const {
    const int c = cellOf(p);
    return c >= 0 && static_[std::size_t(c)];
  }
  // Static cells as an 8-bit image of the grid's size (255 static).
  cv::Mat cells() const;
  int staticCellCount() const { return static_count_; }
  // The fraction of the image the mask covers.
  double coverage() const { return static_.empty() ? 0.0 : double(static_count_) / double(static_.size()); }
  void reset();

 private:
  int cellOf(cv::Point2f p) const {
    const int x = int(p.x) / p_.cell, y = int(p.y) / p_.cell;
    if (p.x < 0 || p.y < 0 || x >= cols_ || y >= rows_) return -1;
    return y * cols_ + x;
  }

  StaticMaskParams p_;
  int cols_ = 0, rows_ = 0, static_count_ = 0;
  std::vector<float> seen_, still_;
  std::vector<uint8_t> static_;
  std::vector<float> flow_;  // scratch
};

// The top edge of what the camera sees fixed at the bottom of the picture: a
// bonnet, a dashboard, a black bar, burned-in text. Its features are too few
// and too shiny (a bonnet mirrors the moving scene) for the feature mask, but
// its outline is a near-horizontal edge that stays where it is while the road
// streams past: the mean of the signed vertical gradient over moving frames
// keeps it and cancels the road's.
class FixedBottomEdge {
 public:
  // A frame (8-bit grey) of a moving scene.
  void update(const cv::Mat& gray);
  // The lowest image row that shows the road: above the fixed edge, or the
  // image's last row when there is none (or too few frames to tell yet).
  double lowestRoadRow() const { return lowest_row_; }
  int frames() const { return frames_; }
  // Enough frames were seen to tell whether there is a fixed foreground.
  bool known() const { return frames_ >= kMinFrames; }
  void reset();

 private:
  static constexpr int kScale = 4;         // the work is done at a quarter of the size
  static constexpr double kBand = 0.3;     // of the height, at the bottom, where it is looked for (nearer the
                                           // horizon the road itself hardly moves)
  static constexpr int kMinFrames = 25;      // a second at 25 fps: a dash passes twice
  static constexpr float kEdge = 60;         // Sobel of a clear edge (15 grey levels a pixel at this size)
  static constexpr float kPersistence = 0.8f;  // of the frames that showed it with its sign
  cv::Mat small_, dx_, dy_, mean_;
  int frames_ = 0;
  double lowest_row_ = 0;
  cv::Size size_;
  std::vector<int> column_rows_;  // scratch
};

}  // namespace ppd::odo
