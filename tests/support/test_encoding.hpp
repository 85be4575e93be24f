// How the tests encode the drives they analyse afterwards.
#pragma once

namespace ppd::test {

// libvpx in its good-quality mode (vp8enc's default deadline), which gives
// the same file on any machine. Its realtime mode (deadline=1) adapts to the
// CPU time left: on a loaded CI machine it made another video of the same
// drive, and the playbin test then found other events (CI stop 22).
inline constexpr const char* kVp8Encoder = "vp8enc cpu-used=8";

}  // namespace ppd::test
