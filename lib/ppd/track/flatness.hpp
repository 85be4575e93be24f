// Flat on the road or standing on it? (issue 24, KITTI 00: HOG windows on
// the asphalt tracked as cars and closing on us as a "near collision").
//
// A detector's box on a patch of road scales like an upright object's box
// as the car nears it (the road's perspective is self-similar), so neither a
// box nor a track's boxes tell the two apart. The pixels do: between two
// frames the road's pixels move by the homography of the ground plane and the
// ego's motion, an upright object's do not. judgeFlatness predicts the
// object's pixels in the current frame from the previous frame three ways
// and asks which prediction matches them (zero-mean normalised
// cross-correlation over a grid of samples in the box):
//   road:    the ground plane's motion, pixel by pixel (a marking, a shadow,
//            a crack: static and flat);
//   upright: a scaling about the box's foot by what the road does there (a
//            parked car: static and upright);
//   box:     the box's own motion, from its previous box to this one (a car
//            moving with us).
// Flat when the road's prediction is good and beats both others; upright
// when one of the others beats it. Nothing is said when the three barely
// differ (the ego at a standstill, a far box), for a box without texture, or
// for a box as tall as a car would be there (FlatnessParams::max_height).
#pragma once

#include "ppd/camera.hpp"
#include "ppd/track/ground_ekf.hpp"

#include <opencv2/core.hpp>

#include <cmath>
#include <optional>

namespace ppd::track {

// The homography taking a pixel of the current frame to where the same road
// point was in the previous frame, given both frames' roads and ego poses;
// nothing if a matrix is singular.
std::optional<cv::Matx33d> roadMotion(const GroundPlane& previous_road, const EgoPose& previous,
                                      const GroundPlane& road, const EgoPose& current);

struct FlatnessParams {
  int samples = 24;            // grid samples across and down the box
  double min_contrast = 4.0;   // grey levels: the box's standard deviation below which nothing is said
  // px: the mean distance between the road's prediction and another's below
  // which nothing is said (a textured road's NCC tells 2 px apart).
  double min_parallax = 2.0;
  double min_match = 0.6;      // NCC the winning prediction needs
  double margin = 0.1;         // NCC by which it must beat the others
  double min_valid = 0.7;      // share of the samples each prediction must find inside the previous crop
  // Camera heights: a box whose thing, standing on the road, would be taller
  // than this is not judged (a car reaches about the horizon).
  double max_height = 0.9;
};

enum class Flatness { Unknown, Flat, Upright };

// A grey image crop and where it lies in its frame.
struct GreyCrop {
  cv::Mat pixels;  // CV_8UC1
  cv::Point origin;
};

// What judgeFlatness measured: each prediction's NCC (NaN: not measured) and
// the mean distance of the road's prediction from the upright one's and the
// box's, in px.
struct FlatnessScores {
  double road = NAN, upright = NAN, moved = NAN;
  double parallax_upright = NAN, parallax_moved = NAN;
};

// The object boxed `previous_box` in the previous frame (`previous` holds the
// pixels around it) and `box` now (`current` holds them), with the road's
// motion from roadMotion(). `road` is the current frame's (for the horizon).
Flatness judgeFlatness(const GreyCrop& previous, const cv::Rect2f& previous_box, const GreyCrop& current,
                       const cv::Rect2f& box, const cv::Matx33d& road_motion, const GroundPlane& road,
                       const FlatnessParams& p = FlatnessParams(), FlatnessScores* scores = nullptr);

}  // namespace ppd::track
