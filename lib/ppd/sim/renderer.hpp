// Renders what a dashcam sees in the simulated world: textured road with lane
// markings, sidewalks, facades and trees, vehicles as textured boxes,
// pedestrians with a walking gait, with a depth buffer for occlusion.
#pragma once

#include "ppd/camera.hpp"
#include "ppd/sim/world.hpp"

#include <opencv2/core.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace ppd::sim {

struct RenderOptions {
  double noise_sigma = 0.0;    // sensor noise, grey levels (Gaussian)
  double exposure_wobble = 0;  // relative gain change amplitude (0.05 = ±5 %), slow
  bool motion_blur = false;    // blur along the image by the ego's motion
  // Images for vehicle rears: a folder (for example crops/vehicles), or a text
  // file listing them (ppd-train-detector --write-split).
  std::string texture_folder;
};

// Where an object is in a rendered frame.
struct ObjectView {
  int index = 0;
  cv::Rect box;          // projection of the whole object, clipped to the frame
  cv::Rect visible_box;  // tight box of its pixels not hidden by others
  double occlusion = 0;  // hidden fraction of its pixels, 0 to 1
  int pixels = 0;        // its pixels on screen, hidden or not
  double ego_x = 0, ego_z = 0;  // its footprint centre in the ego frame, m
  double range = 0;      // distance from the camera's ground point, m
};

class Renderer {
 public:
  // A camera of `spec`'s field of view, height and pitch, rendering width x height.
  Renderer(const CameraSpec& spec, int width, int height, uint64_t seed,
           const RenderOptions& options = RenderOptions());
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders `frame` into `bgr` (CV_8UC3, reallocated if needed); `views`, if
  // given, receives every object in front of the camera with pixels on screen.
  void render(const FrameState& frame, const Road& road, cv::Mat& bgr,
              std::vector<ObjectView>* views = nullptr);

  const Intrinsics& intrinsics() const;
  const CameraMount& mount() const;
  // Per-pixel id of the last frame: 0 = scenery, object index + 1 otherwise.
  const cv::Mat& idBuffer() const;
  int textureCount() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ppd::sim
