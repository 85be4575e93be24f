// Scene cuts in edited video: the picture jumps to another shot (a cut to a
// zoomed replay, two clips spliced together), so nothing measured across it
// (motion, tracks, events) is real.
//
// Each frame is reduced to a small copy (`width` columns, the frame's aspect
// ratio) and compared with the previous one by two zero-mean normalised
// cross-correlations: of the intensities and of the gradient magnitudes.
// Both are blind to a gain and an offset of the brightness (a tunnel, a
// shadow, the camera's exposure control). Each is searched over small shifts
// (camera shake, turning), and the distance is 1 - the best correlation.
//
// A cut is an outlier against the shot's own recent motion: both distances
// `ratio` times the running median of the last `history` frames (so the
// decision is scale free: fast freeway motion at 25 fps and a 10 Hz city
// drive each set their own level), and the intensity distance above
// `min_distance` (so that a still scene, whose median is noise, needs a real
// change). After a cut the history starts again, for the new shot.
//
// Measured on the five dashcam clips in ../shared/data and KITTI 00
// (docs/odometry.md, "Scene cuts"). Costs about 0.1 ms per 1280x720 frame.
#pragma once

#include <opencv2/core.hpp>

#include <vector>

namespace ppd::odo {

struct SceneCutParams {
  int width = 64;             // columns of the small copy; rows keep the aspect ratio (>= 16)
  int max_shift = 2;          // small-copy pixels searched each way
  int history = 25;           // distances the running medians cover (about 1 s)
  int recent = 3;             // and the latest few: motion that grows (a tree passing
                              // close, a turn) raises the level; a cut is one jump
  int min_history = 5;        // fewer (the first frames of a shot): no decision
  double ratio = 3.0;         // both distances this many times their references
  double min_distance = 0.10; // and the intensity distance at least this
  double floor_intensity = 0.01;  // medians taken as at least these (a still scene)
  double floor_gradient = 0.03;
  double flat_stddev = 1.0;   // grey levels: a small copy below this has no picture
};

struct SceneCut {
  bool cut = false;      // the picture jumped between the previous frame and this one
  bool decided = false;  // false: too little history to decide (start of a shot)
  // The smallest of intensity / its reference, gradient / its reference and
  // ratio * intensity / min_distance: a cut when above `ratio`.
  double score = 0;
  double intensity = 0;  // 1 - ZNCC of the small copies, best shift (0..2)
  double gradient = 0;   // the same, of their gradient magnitudes
};

class SceneCutDetector {
 public:
  explicit SceneCutDetector(const SceneCutParams& p = SceneCutParams());

  // The next frame, 8-bit single channel, any size (a ROI or a strided plane
  // is fine), `dt` seconds after the one before (0: unknown, one step). The
  // first frame, and a frame of another size, start again and are no cut.
  // Throws std::invalid_argument for another type or an empty image.
  //
  // A step longer than the usual one (frames dropped) moves the picture
  // further: its distances are divided by how many usual steps it is before
  // they are judged and remembered.
  SceneCut push(const cv::Mat& gray, double dt = 0);

  // Forgets the previous frame and the history (a seek, a new stream).
  void reset();

  const SceneCutParams& params() const { return p_; }
  long frames() const { return frames_; }

 private:
  // One image of a frame's small copy, row-major, with the integral images of
  // its values and their squares ((w + 1) x (h + 1)).
  struct Plane {
    int w = 0, h = 0;
    std::vector<float> px;
    std::vector<double> sum, sum2;
  };
  struct Prepared {
    Plane intensity, gradient;
    bool flat = true;
  };
  void prepare(Prepared& out);
  // 1 - the best ZNCC of a and b over the shifts.
  double distance(const Plane& a, const Plane& b) const;
  // The median of the latest `last` entries of a history ring.
  double median(const std::vector<double>& ring, int last);
  // What a distance is measured against: the larger of the medians of the
  // whole history and of its recent part, and the floor.
  double reference(const std::vector<double>& ring, double floor);
  void remember(double intensity, double gradient, double dt);

  SceneCutParams p_;
  cv::Size input_{0, 0};
  cv::Mat small_;          // CV_8UC1, reused
  int row_step_ = 1;       // rows of the frame read: every row_step_-th
  Prepared prev_, cur_;
  bool have_prev_ = false;
  std::vector<double> hist_i_, hist_g_;  // rings of `history`, per usual step
  std::vector<double> hist_dt_;          // the steps' times (0: unknown)
  int hist_n_ = 0, hist_head_ = 0;
  std::vector<double> scratch_;
  long frames_ = 0;
};

}  // namespace ppd::odo
