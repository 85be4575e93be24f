// The tracker on a MOTChallenge detection file alone (no images): every
// frame from the first to the last with detections, `fps` frames a second,
// detections as pedestrians. The result is a MOTChallenge result: a row per
// reported track and frame.
#pragma once

#include "ppd/track/mot_format.hpp"
#include "ppd/track/multi_object_tracker.hpp"

#include <vector>

namespace ppd::track {

std::vector<MotBox> trackMotDetections(const std::vector<MotBox>& detections, const TrackerParams& params,
                                       double fps = 25);

}  // namespace ppd::track
