// The recogniser's input from the simulator, without rendering: what an
// odometry and a tracker would report of a simulated drive, under a
// documented noise model, with the sub-events' ground truth beside it (for
// learning the sub-event classifiers) and the labelled events (docs/events.md).
#pragma once

#include "ppd/events/observation.hpp"
#include "ppd/events/recogniser.hpp"
#include "ppd/events/subevents.hpp"
#include "ppd/sim/drive.hpp"

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace ppd::ev {

// What goes wrong between the world and the tracks (docs/events.md).
struct NoiseModel {
  bool enabled = true;
  // Tracks: a monocular camera ranges by the ground plane, so errors grow with range r.
  double lateral_sigma = 0.05, lateral_per_m = 0.01;  // m, + per m of range
  double forward_sigma = 0.10, forward_per_m = 0.04;  // m, + per m of range
  double range_bias = 0.03;         // per-track scale error of the range (sigma)
  double velocity_sigma = 0.3, velocity_per_m = 0.02;  // m/s, + per m of range
  double velocity_correlation = 0.5;  // s: tracker velocities are smoothed
  double miss_rate = 0.10;          // a visible object missing from a frame
  int confirm_frames = 3;           // frames before a new track is reported
  double coast = 2.5;               // s a track goes on, predicted, after leaving the view
  double vehicle_range = 80, pedestrian_range = 50;  // m the detector reaches
  double min_forward = 1.5;         // m: the bonnet hides what is closer
  // Ego (visual odometry): speed with a scale error and noise growing with speed.
  double speed_scale = 0.02;        // sigma of the scale error of the drive
  double speed_sigma = 0.05, speed_per_mps = 0.02;
  double accel_sigma = 0.3;         // m/s²
  double yaw_rate_sigma = 0.01;     // rad/s
  double ego_correlation = 0.3;     // s
  // Visual odometry reads a creeping car as standing (too little image
  // motion), then catches up within a few frames, its acceleration spiking.
  double deadband_speed = 1.0;      // m/s below which a car that stood reads 0
  double catch_up = 0.2;            // s to catch up once above it
};

// Ground truth of each sub-event at one frame: for the ego car, and for each
// object (by track id) in the world.
struct FrameTruth {
  std::vector<uint8_t> ego;                          // per vocabulary row
  std::map<uint64_t, std::vector<uint8_t>> tracks;   // per track id, per row
};

struct ObservedClip {
  std::string id;
  std::vector<FrameObs> frames;
  std::vector<FrameTruth> truth;  // same length as frames
  std::vector<LabelledInterval> labels;
  std::vector<sim::LabelledEvent> events;  // the full labels, with context
};

// Track ids are object index + 1.
ObservedClip observe(sim::Drive& drive, const NoiseModel& noise, uint64_t seed, const std::string& id);
// One scenario file at a seed, at `fps`.
ObservedClip observeScenario(const std::string& file, uint64_t seed, const NoiseModel& noise, double fps);

// Adds a clip's windows to the sub-event classifiers' counts.
void learnSubEvents(SubEventModel& model, const ObservedClip& clip);

// The learner's view of a clip: its detected sub-events and its labels.
Clip toClip(const SubEventModel& model, const ObservedClip& clip);

}  // namespace ppd::ev
