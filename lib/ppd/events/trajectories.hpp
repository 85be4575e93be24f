// Trajectories as ppdmetadump writes them (docs/metadata.md, one JSON record
// per buffer with "ego_motion" and "tracks"), read back as the recogniser's
// input, so that recorded drives can be taught from without GStreamer.
#pragma once

#include "ppd/events/observation.hpp"
#include "ppd/events/recogniser.hpp"

#include <stdexcept>
#include <string>
#include <vector>

namespace ppd::ev {

// Records without ego motion are skipped; times are the records' pts, in
// seconds. Throws std::runtime_error naming the file and line.
std::vector<FrameObs> readTrajectories(const std::string& path);

// The events ppdevents attached, as ppdmetadump wrote them: the last update of
// each event id, in the order of their first report. Times are stream times
// in seconds. Throws std::runtime_error naming the file and line.
std::vector<Detection> readRecordedEvents(const std::string& path);

// The labelled events of a simulated drive's ground truth (ppdsimsrc
// ground-truth=..., docs/scenarios.md). Throws std::runtime_error.
std::vector<LabelledInterval> readGroundTruthEvents(const std::string& path);

}  // namespace ppd::ev
