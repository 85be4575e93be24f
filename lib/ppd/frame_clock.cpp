#include "ppd/frame_clock.hpp"

#include <algorithm>
#include <cmath>

namespace ppd {

double FrameClock::step() const {
  if (caps_step_ > 0) return caps_step_;
  if (measured_step_ > 0) return measured_step_;
  return kDefaultStep;
}

FrameTime FrameClock::push(std::optional<int64_t> running_ns) {
  FrameTime f;
  f.first = !have_last_;
  f.untimed = !running_ns.has_value();
  const double step_s = step();
  if (running_ns)
    f.ns = *running_ns;
  else
    f.ns = have_last_ ? last_ + int64_t(std::llround(step_s * 1e9)) : 0;
  f.t = double(f.ns) / 1e9;
  f.before = have_last_ ? double(last_) / 1e9 : 0;
  f.dt = have_last_ && f.ns > last_ ? double(f.ns - last_) / 1e9 : step_s;
  if (have_last_) {
    f.backwards = f.ns < last_;
    f.behind = f.ns <= latest_;
    f.gap = gap_pending_ || (max_gap_ > 0 && f.ns > last_ && f.dt > max_gap_);
    if (!f.untimed && last_timed_ && f.ns > last_ && f.dt < 1.0) measured_step_ = f.dt;
  }
  gap_pending_ = false;
  last_timed_ = !f.untimed;
  latest_ = have_last_ ? std::max(latest_, f.ns) : f.ns;
  have_last_ = true;
  last_ = f.ns;
  frames_++;
  return f;
}

void FrameClock::reset() {
  have_last_ = last_timed_ = gap_pending_ = false;
  last_ = latest_ = 0;
  measured_step_ = 0;
  frames_ = 0;
}

}  // namespace ppd
