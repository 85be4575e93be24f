// The thresholds of docs/events.md, in one place: the simulator labels its
// drives by them (ppd/sim/labels.hpp) and the recogniser checks each event
// it reports against them (ppd/events/definitions.hpp), so neither module
// needs the other.
#pragma once

namespace ppd {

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

}  // namespace ppd
