// Writes what really happened in a simulated drive: per frame the ego pose,
// speed and acceleration and every object in view (box, occlusion, position),
// per drive the labelled events (JSON), and the camera poses in KITTI format.
#pragma once

#include "ppd/sim/drive.hpp"
#include "ppd/sim/renderer.hpp"

#include <cstdio>
#include <string>
#include <vector>

namespace ppd::sim {

class GroundTruthWriter {
 public:
  // Opens `json_path` (and the KITTI poses file beside it, see posesPath) for
  // writing; throws std::runtime_error when it cannot.
  GroundTruthWriter(const std::string& json_path, const Drive& drive, const Intrinsics& k,
                    const CameraMount& mount);
  ~GroundTruthWriter();
  GroundTruthWriter(const GroundTruthWriter&) = delete;
  GroundTruthWriter& operator=(const GroundTruthWriter&) = delete;

  // Frames in order, each once.
  void addFrame(const FrameState& frame, const std::vector<ObjectView>& views);
  // A frame a live camera did not capture (it fell behind the clock): the
  // ego's state, "captured": false and no objects, so that the file still
  // has every frame of the drive at its index.
  void addUncapturedFrame(const FrameState& frame);
  // Writes the events and closes both files. Called by the destructor if not before.
  void finish(const std::vector<LabelledEvent>& events);
  bool ok() const { return ok_; }

  // "drive.json" -> "drive.poses.txt"
  static std::string posesPath(const std::string& json_path);

 private:
  void write(const std::string& s);
  void writeFrame(const FrameState& frame, const std::vector<ObjectView>* views);  // null: not captured
  std::FILE* json_ = nullptr;
  std::FILE* poses_ = nullptr;
  CameraMount mount_;
  bool first_frame_ = true, have_origin_ = false, ok_ = true;
  double origin_[12] = {};
};

// The KITTI pose (3x4 row-major [R|t], camera k in camera-0 coordinates: x
// right, y down, z forward) of a camera at ego pose `p`, given frame 0's.
void kittiPose(const Pose2& first, const Pose2& p, const CameraMount& mount, double out[12]);

}  // namespace ppd::sim
