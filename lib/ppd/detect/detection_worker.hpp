// A detector on a thread of its own, so that the stream does not wait for
// it (issue 26): the caller hands it one frame's work at a time and goes on
// with the next frames; each hand-over gives back a ticket that says when
// that frame's detections are ready. One frame is detected at a time: a
// caller that hands over while the worker is busy waits for it.
//
// Nothing here knows frames or GStreamer: the task is any function that
// fills a list of detections (ppddetect's maps the buffer, converts it and
// runs RoadUserDetector), and a task that throws reports its message in the
// ticket instead.
#pragma once

#include "ppd/detect/detection.hpp"

#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace ppd::det {

// How many threads OpenCV's parallel loops (the DNN's layers) should use
// for a detector on a machine of `cores` (issue 26); 0: OpenCV's own
// choice (every core) is right. `requested` > 0 is taken as given. With the
// detector on a thread of its own (`own_thread`), one core fewer than the
// machine has, at least one: the streaming thread works beside it
// (odometry, tracking), and a forward pass split over every core makes the
// two take turns while each split layer waits for its slowest part.
int detectorThreads(int requested, bool own_thread, int cores);

class DetectionWorker {
 public:
  using Task = std::function<void(std::vector<Detection>& found)>;

  // What one task gave: filled by the worker, read once `ready(ticket)`.
  struct Ticket {
    std::vector<Detection> found;
    std::string error;     // the task threw: its message
    double wall_ms = 0;    // how long the task took
    bool done = false;     // under the worker's lock
  };

  DetectionWorker();
  ~DetectionWorker();  // waits for the running task
  DetectionWorker(const DetectionWorker&) = delete;
  DetectionWorker& operator=(const DetectionWorker&) = delete;

  // True while a task runs.
  bool busy() const;
  // Runs `task` on the worker, after the running one if any (this waits).
  std::shared_ptr<const Ticket> start(Task task);
  // The ticket's task has finished (its fields may be read).
  bool ready(const Ticket& ticket) const;
  // Waits until no task runs.
  void waitIdle();

 private:
  void run();

  mutable std::mutex mutex_;
  std::condition_variable wake_, idle_;
  Task task_;
  std::shared_ptr<Ticket> ticket_;
  bool running_ = false, quit_ = false;
  std::thread thread_;  // last: started once the rest exists
};

}  // namespace ppd::det
