// What the event recogniser sees of one frame: the ego state and the tracks.
// Filled from simulator ground truth with a noise model (ppd/eval/sim_input.hpp)
// for training and evaluation, or by the ppdevents element from the
// PpdEgoMotionMeta and PpdTracksMeta of a buffer.
#pragma once

#include "ppd/vocabulary.hpp"

#include <cstdint>
#include <vector>

namespace ppd::ev {

using ppd::ObjectClass;
using ppd::objectClassName;

struct TrackObs {
  uint64_t id = 0;
  ObjectClass cls = ObjectClass::Vehicle;
  // Ego frame (X lateral, right positive; Z forward), metres: the ground point
  // of the object's face nearest the camera (the rear of a car ahead).
  double x = 0, z = 0;
  double vx = 0, vz = 0;  // velocity relative to the ego car, m/s
  double world_x = 0, world_z = 0;  // drive frame, m
  // The tracker's prediction, not a measurement: the track is lost for the
  // moment (ppdtrack's LOST state, a passing car coasting out of view).
  bool predicted = false;
  // A detection was matched to the track in this frame (ppdtrack's missed ==
  // 0). A confirmed track missed for a few frames keeps its box and range
  // from the tracker's motion model: a prediction as well, though not LOST.
  bool matched = true;
  // The track's box in the picture, pixels; 0 when not known (the noise
  // model's tracks, recordings stripped of boxes). How the box scales with
  // the range tells an upright object from a flat one (definitions.hpp).
  double box_w = 0, box_h = 0;
};

struct FrameObs {
  int64_t index = 0;  // frame number in the stream
  double t = 0;       // seconds
  bool ego_valid = true;
  double x = 0, z = 0, yaw = 0;  // ego pose, drive frame (yaw positive turns right)
  double speed = 0;              // m/s
  double accel = 0;              // longitudinal, m/s², negative braking
  double yaw_rate = 0;           // rad/s, positive turning right
  std::vector<TrackObs> tracks;
};

}  // namespace ppd::ev
