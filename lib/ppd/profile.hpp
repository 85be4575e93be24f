// Where a frame's time goes, stage by stage: the CPU time of named stages
// of one component's frame loop, for benchmarks and GST_LOG, at no cost
// when nobody asks (a null profile times nothing).
//
// Two clocks per stage: this thread's CPU time, and the process's, which
// also counts the worker threads a stage starts (OpenCV's dnn forward).
// Neither counts other processes, so a busy shared machine changes them
// far less than wall time.
#pragma once

#include <ctime>
#include <string>
#include <vector>

namespace ppd {

inline double cpuMs(clockid_t clock) {
  timespec t{};
  clock_gettime(clock, &t);
  return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
}

class StageProfile {
 public:
  struct Stage {
    std::string name;
    double thread_ms = 0, process_ms = 0;  // summed over the calls
    long calls = 0;
  };

  void add(const char* name, double thread_ms, double process_ms) {
    for (Stage& s : stages_)
      if (s.name == name) {
        s.thread_ms += thread_ms;
        s.process_ms += process_ms;
        s.calls++;
        return;
      }
    stages_.push_back({name, thread_ms, process_ms, 1});
  }
  const std::vector<Stage>& stages() const { return stages_; }
  void clear() { stages_.clear(); }

 private:
  std::vector<Stage> stages_;  // in the order first met
};

// Times the scope it lives in as one call of `stage`.
class StageTimer {
 public:
  StageTimer(StageProfile* profile, const char* stage) : profile_(profile), stage_(stage) {
    if (!profile_) return;
    thread0_ = cpuMs(CLOCK_THREAD_CPUTIME_ID);
    process0_ = cpuMs(CLOCK_PROCESS_CPUTIME_ID);
  }
  ~StageTimer() { stop(); }
  // Ends the stage before the scope does (once).
  void stop() {
    if (profile_)
      profile_->add(stage_, cpuMs(CLOCK_THREAD_CPUTIME_ID) - thread0_, cpuMs(CLOCK_PROCESS_CPUTIME_ID) - process0_);
    profile_ = nullptr;
  }
  StageTimer(const StageTimer&) = delete;
  StageTimer& operator=(const StageTimer&) = delete;

 private:
  StageProfile* profile_;
  const char* stage_;
  double thread0_ = 0, process0_ = 0;
};

}  // namespace ppd
