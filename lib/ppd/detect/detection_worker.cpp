#include "ppd/detect/detection_worker.hpp"

#include <algorithm>
#include <chrono>
#include <exception>

#ifdef __linux__
#include <pthread.h>
#endif

namespace ppd::det {

int detectorThreads(int requested, bool own_thread, int cores) {
  if (requested > 0) return requested;
  return own_thread ? std::max(1, cores - 1) : 0;
}

DetectionWorker::DetectionWorker() : thread_([this] { run(); }) {}

DetectionWorker::~DetectionWorker() {
  {
    std::unique_lock<std::mutex> lock(mutex_);
    idle_.wait(lock, [this] { return !running_; });
    quit_ = true;
  }
  wake_.notify_one();
  thread_.join();
}

bool DetectionWorker::busy() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return running_;
}

std::shared_ptr<const DetectionWorker::Ticket> DetectionWorker::start(Task task) {
  auto ticket = std::make_shared<Ticket>();
  {
    std::unique_lock<std::mutex> lock(mutex_);
    idle_.wait(lock, [this] { return !running_; });
    task_ = std::move(task);
    ticket_ = ticket;
    running_ = true;
  }
  wake_.notify_one();
  return ticket;
}

bool DetectionWorker::ready(const Ticket& ticket) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return ticket.done;
}

void DetectionWorker::waitIdle() {
  std::unique_lock<std::mutex> lock(mutex_);
  idle_.wait(lock, [this] { return !running_; });
}

void DetectionWorker::run() {
#ifdef __linux__
  // Named, so that top, perf and ppd-bench-pipeline can tell its CPU apart.
  pthread_setname_np(pthread_self(), "ppd-detect");
#endif
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [this] { return running_ || quit_; });
    if (!running_) return;  // quit, nothing left to run
    Task task = std::move(task_);
    std::shared_ptr<Ticket> ticket = std::move(ticket_);
    lock.unlock();
    // The ticket is the caller's to read only once done: no lock needed here.
    const auto t0 = std::chrono::steady_clock::now();
    try {
      task(ticket->found);
    } catch (const std::exception& e) {
      ticket->found.clear();
      ticket->error = e.what();
    }
    ticket->wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    lock.lock();
    ticket->done = true;
    running_ = false;
    idle_.notify_all();
  }
}

}  // namespace ppd::det
