// Ground-truth driving events, computed from simulated motion by the written
// rules of docs/events.md (never typed by hand).
#pragma once

#include "ppd/sim/world.hpp"

#include <string>
#include <vector>

namespace ppd::sim {

// The thresholds of docs/events.md, in one place.
struct EventRules {
  double g = 9.81;
  double braking = 1.0;                // m/s²: deceleration that counts as braking
  double sudden_stop_peak = 0.4 * 9.81;  // m/s²
  double stop_speed = 0.5;             // m/s: "stopped" at the end of a sudden stop
  double sudden_stop_window = 3.0;     // s from the peak to below stop_speed
  double long_stop_speed = 0.3;        // m/s
  double long_stop_duration = 15.0;    // s
  double accelerating = 1.0;           // m/s²: acceleration that counts
  double sudden_accel_peak = 0.3 * 9.81;  // m/s²
  double sudden_accel_hold = 1.0;      // s at or above the peak threshold
  double pass_near = 5.0;              // m ahead / behind that makes a pass
  double pass_far = 15.0;              // m ahead where a pass starts or ends
  double pass_lanes = 2.5;             // lane widths to the side where a pass counts: the next lane or the one beyond
  double cause_pedestrian_range = 40;  // m ahead, pedestrian in the ego's path
  double cause_vehicle_range = 50;     // m ahead, vehicle in the ego's lane
  double path_half_width = 2.0;        // m: the ego's path, either side of its centre
  double cut_in_range = 30;            // m ahead where a cut-in ends
  double lateral_motion = 0.2;         // m/s: a lane change under way
  double tailgate_headway = 1.0;       // s
  double tailgate_duration = 3.0;      // s
  double tailgate_min_speed = 5.0;     // m/s
  double near_collision_ttc = 2.0;     // s
  double near_collision_duration = 0.2;  // s
  double ego_front = 2.0;              // m from the camera to the front bumper
};

struct LabelledEvent {
  std::string type;  // "sudden-stop-pedestrian", "overtake", …
  long long first_frame = 0, last_frame = 0;
  double t_start = 0, t_end = 0;  // drive time of those frames, s
  std::vector<std::string> actors;
  std::vector<int> actor_indices;
  std::string cause;  // "pedestrian", "vehicle" or ""
  double mean_speed = 0, distance = 0;
  Pose2 start, end;
  double stop_distance = 0, peak_deceleration = 0;
};

std::vector<LabelledEvent> labelEvents(const ChapterTrajectory& chapter,
                                       const EventRules& rules = EventRules());

}  // namespace ppd::sim
