// The paper's verification of pedestrian candidates (section 5, Figure 5,
// equation 4): a box of background is inpainted from its surroundings into
// something much like itself, a person is not. The box is inpainted from a
// margin of context around it, and the inpainted region I1 is compared with
// the original I2 pixel by pixel, each inpainted pixel against the best
// match among the original's pixels within a few pixels of it (inpainting
// pastes square patches, so the background it rebuilds is shifted, not
// wrong), weighted by a pedestrian-shaped prior s(p):
//
//   d(I1, I2) = 1/N(Ω) · Σ_{p ∈ Ω} min_k f(I1(p), I2(p - k)) · s(p)
//
// f is 1 where the best-matching shifted pixel is close enough. "min" as
// printed would ask every shifted pixel to match, which contradicts the
// text's "find the best matched pixel": here min is taken over the pixel
// difference inside f, the best match. s(p) is scaled to mean 1 over Ω, so
// d runs from 0 (nothing alike) to 1 (all alike), like Figure 5's values.
// dissimilarity() is 1 - d; a candidate is kept when it exceeds the threshold.
#pragma once

#include <opencv2/core.hpp>

#include <vector>

namespace ppd::det {

enum class InpaintMethod {
  Exemplar,      // patches copied from the context (Criminisi-like), this file's own
  Telea,         // cv::inpaint, fast marching diffusion: smooth, not textured
  NavierStokes,  // cv::inpaint, fluid-flow diffusion
  ShiftMap,      // cv::xphoto::inpaint shift-map: exemplar-based, 40-80 ms a box
};
const char* inpaintMethodName(InpaintMethod m);

struct InpaintingParams {
  InpaintMethod method = InpaintMethod::Exemplar;
  // Context inpainted from, each side of the box, in box heights.
  float margin = 0.25f;
  // Boxes are scaled to this height (up or down) before anything else: the
  // cost, and what shift_radius and patch mean, are the same for near and
  // far pedestrians.
  int working_height = 48;
  // |k| (Chebyshev) of the shifted-pixel match, pixels at working size. At
  // 2 a leg 3 px wide at 48 px is matched by the background beside it.
  int shift_radius = 1;
  // f = 1 when a shifted pixel is within this many grey levels (every channel).
  int pixel_tolerance = 32;
  // s(p): the pedestrian-shaped prior; false: uniform (equation 4 without it).
  bool shape_prior = true;
  // Kept when dissimilarity() is above this (Figure 5 keeps d = 0.42, 0.31
  // and drops 0.75, 0.84, i.e. dissimilarity 0.58 and 0.69 kept).
  float threshold = 0.35f;
  int patch = 7;  // Exemplar: patch side, working pixels
};

class InpaintingVerifier {
 public:
  explicit InpaintingVerifier(const InpaintingParams& params = InpaintingParams());

  // 1 - d(I1, I2) for `box` of an 8-bit grey or BGR frame, 0 (the box is
  // just its background) to 1 (nothing like it). A box clipped by the frame
  // is verified on its visible part with whatever context the frame has; an
  // empty box, or one without any context, gives 1: what cannot be judged
  // is not thrown away.
  float dissimilarity(const cv::Mat& image, const cv::Rect& box);
  bool keep(const cv::Mat& image, const cv::Rect& box) { return dissimilarity(image, box) > p_.threshold; }

  const InpaintingParams& params() const { return p_; }
  // Of the last dissimilarity(): the crop at working size, its inpainted
  // version and where the box lies in them (for figures and debugging).
  const cv::Mat& lastOriginal() const { return original_; }
  const cv::Mat& lastInpainted() const { return inpainted_; }
  cv::Rect lastHole() const { return hole_; }
  // s(p) for a box of `size` working pixels, mean 1 (CV_32F).
  static cv::Mat shapeWeight(cv::Size size, bool prior = true);

 private:
  void inpaint();
  void inpaintExemplar();
  float similarity();

  InpaintingParams p_;
  cv::Mat original_, inpainted_, mask_, scratch_, valid_, weight_;
  cv::Rect hole_;
  std::vector<cv::Point> sources_;
  std::vector<cv::Point3i> front_;  // x, y, known pixels around
};

}  // namespace ppd::det
