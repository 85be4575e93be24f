// The clock of the analysis elements (ppdodometry, ppdtrack, ppdevents,
// ppddiarysink), one rule for all: a frame's time is its running time. A
// frame without one stands one frame step after the frame before: the step
// of the caps' frame rate, else the last step measured between two timed
// frames (under a second), else 1/30 s. A frame whose time is before the
// last one's (timestamps that went backwards) restarts the clock there, as
// a camera that restarted would; a frame more than the element's longest
// gap after the one before, or after a `ppd-gap`, is across a gap. A flush
// starts the clock again. What each element does at a gap or a step back
// is its own (measure again, start the tracks again, leave the frame out of
// the events). Times are counted in nanoseconds, so that steps are exact.
#pragma once

#include <cstdint>
#include <optional>

namespace ppd {

// One frame on the clock.
struct FrameTime {
  int64_t ns = 0;          // the running time, or the one inferred
  double t = 0;            // s: the same
  double before = 0;       // s: the frame before's (0 for the first)
  double dt = 0;           // s since the frame before; one frame step for the
                           // first frame and for one not after the frame before
  bool first = false;      // the first frame since the start (or a reset)
  bool untimed = false;    // the frame had no time: `ns` is inferred
  bool backwards = false;  // its time is before the frame before's
  bool behind = false;     // not after the latest time since the start
  bool gap = false;        // after a gap (longer than the longest, or marked)
};

class FrameClock {
 public:
  static constexpr double kDefaultStep = 1.0 / 30;

  // The caps' frame duration, s (0 or less: not known).
  void setFrameStep(double s) { caps_step_ = s; }
  // Frames further apart than this many seconds are across a gap (0 or
  // less: never by their times).
  void setMaxGap(double s) { max_gap_ = s; }
  // The next frame is across a gap (a `ppd-gap` event came).
  void markGap() { gap_pending_ = true; }

  // The next frame, with its running time in ns or none.
  FrameTime push(std::optional<int64_t> running_ns);

  // The step, s, an untimed frame is taken to be after the one before.
  double step() const;
  // Frames pushed since the start (or reset).
  uint64_t frames() const { return frames_; }
  // Forgets every frame (a flush, a new stream); the caps' step stays.
  void reset();

 private:
  double caps_step_ = 0, max_gap_ = 0, measured_step_ = 0;
  bool have_last_ = false, last_timed_ = false, gap_pending_ = false;
  int64_t last_ = 0, latest_ = 0;
  uint64_t frames_ = 0;
};

}  // namespace ppd
