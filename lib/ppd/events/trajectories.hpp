// Trajectories as ppdmetadump writes them (docs/metadata.md, one JSON record
// per buffer with "ego_motion" and "tracks"), read back as the recogniser's
// input, so that recorded drives can be taught from without GStreamer.
#pragma once

#include "ppd/events/observation.hpp"

#include <stdexcept>
#include <string>
#include <vector>

namespace ppd::ev {

// Records without ego motion are skipped; times are the records' pts, in
// seconds. Throws std::runtime_error naming the file and line.
std::vector<FrameObs> readTrajectories(const std::string& path);

}  // namespace ppd::ev
