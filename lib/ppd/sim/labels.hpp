// Ground-truth driving events, computed from simulated motion by the written
// rules of docs/events.md (never typed by hand).
#pragma once

#include "ppd/event_rules.hpp"
#include "ppd/sim/world.hpp"

#include <string>
#include <vector>

namespace ppd::sim {

// The rules the labels follow are the recogniser's (ppd/event_rules.hpp).
using ppd::EventRules;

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
