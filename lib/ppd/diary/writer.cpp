// ppd::diary::DiaryWriter: a drive's writes queued by the caller and done
// by a thread of the writer's own, retried while the diary fails.
#include "ppd/diary/writer.hpp"

namespace ppd::diary {

namespace {

// Failures that no retry mends: the location is not a diary this run can write.
bool fatal(DiaryError::Kind k) {
  return k == DiaryError::Kind::ReadOnly || k == DiaryError::Kind::CannotOpen || k == DiaryError::Kind::Corrupt ||
         k == DiaryError::Kind::NewerSchema;
}

}  // namespace

DiaryWriter::DiaryWriter(std::unique_ptr<Diary> diary, std::string location, int64_t max_bytes, Listener listener,
                         WriterOptions options)
    : diary_(std::move(diary)),
      location_(std::move(location)),
      max_bytes_(max_bytes),
      listener_(std::move(listener)),
      options_(options),
      failing_(options.failing),
      thread_(&DiaryWriter::run, this) {}

DiaryWriter::~DiaryWriter() { finish(std::chrono::milliseconds(0)); }

// ---- the caller's side: queue and return ----------------------------------

void DiaryWriter::beginDrive(const DriveInfo& info) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (drive_asked_ || given_up_) return;
  drive_asked_ = true;
  queue_.drive = info;
  queued_++;
  work_ = true;
  wake_.notify_one();
}

void DiaryWriter::addSample(const TrajectorySample& s) {
  std::size_t dropped = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (given_up_) return;
    queue_.samples.push_back(s);
    queued_++;
    dropped = bound(queue_);
  }
  if (dropped) notify({WriterNotice::What::Dropped, DiaryError::Kind::Other, false, "the trajectory", "", dropped});
}

void DiaryWriter::setTotals(const DriveTotals& totals) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (given_up_) return;
  queue_.totals = totals;
  queued_++;
}

void DiaryWriter::putEvent(const Event& e, std::vector<Track> actor_tracks) {
  std::size_t dropped = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (given_up_) return;
    queue_.events[e.event_id] = QueuedEvent{e, std::move(actor_tracks)};
    queued_++;
    dropped = bound(queue_);
    work_ = true;
    wake_.notify_one();
  }
  if (dropped) notify({WriterNotice::What::Dropped, DiaryError::Kind::Other, false, "an event", "", dropped});
}

void DiaryWriter::addClip(uint64_t event_id, const Clip& clip) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (given_up_) return;
  queue_.clips.push_back({event_id, clip});
  queued_++;
  bound(queue_);  // only clips can have grown: counted, told when the drive ends
  work_ = true;
  wake_.notify_one();
}

void DiaryWriter::addGap(const Gap& gap) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (given_up_) return;
  queue_.gaps.push_back(gap);
  queued_++;
  work_ = true;
  wake_.notify_one();
}

void DiaryWriter::commit() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (given_up_) return;
  queue_.commit = true;
  queued_++;
  work_ = true;
  wake_.notify_one();
}

bool DiaryWriter::drain(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  const uint64_t target = queued_, passes = passes_;
  work_ = true;
  wake_.notify_one();
  // A full disk is not waited out: once a pass fails for a reason that a
  // wait does not mend, the drain ends (the writer still retries).
  written_cv_.wait_for(lock, timeout, [&] {
    return written_ >= target || interrupted_ || done_ || (passes_ > passes && hopeless_);
  });
  return written_ >= target;
}

void DiaryWriter::interrupt() {
  std::lock_guard<std::mutex> lock(mutex_);
  interrupted_ = true;
  written_cv_.notify_all();
}

void DiaryWriter::resume() {
  std::lock_guard<std::mutex> lock(mutex_);
  interrupted_ = false;
}

void DiaryWriter::finish(std::chrono::milliseconds timeout) {
  if (!thread_.joinable()) return;
  drain(timeout);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
    wake_.notify_all();
  }
  thread_.join();
}

WriterCounts DiaryWriter::counts() const {
  std::lock_guard<std::mutex> lock(mutex_);
  WriterCounts c = counts_;
  c.events_waiting = thread_ids_.size();
  for (const auto& [id, e] : queue_.events)
    if (!thread_ids_.count(id)) c.events_waiting++;
  c.samples_dropped += diary_dropped_;
  c.samples_waiting = thread_samples_ + queue_.samples.size();
  c.clips_waiting = thread_clips_ + queue_.clips.size();
  c.gaps_waiting = thread_gaps_ + queue_.gaps.size();
  return c;
}

// Under mutex_: past a bound, the oldest of what is waiting goes (never
// what is written). Returns how many rows went.
std::size_t DiaryWriter::bound(Work& w) {
  std::size_t dropped = 0;
  if (w.samples.size() > options_.max_samples) {
    const std::size_t n = std::max<std::size_t>(1, options_.max_samples / 10);
    w.samples.erase(w.samples.begin(), w.samples.begin() + std::min(n, w.samples.size()));
    counts_.samples_dropped += n;
    dropped += n;
  }
  while (w.events.size() > options_.max_events) {
    w.events.erase(w.events.begin());
    counts_.events_dropped++;
    dropped++;
  }
  while (w.clips.size() > options_.max_clips) {
    w.clips.pop_front();
    counts_.clips_dropped++;
  }
  return dropped;
}

void DiaryWriter::notify(const WriterNotice& n) {
  if (listener_) listener_(n);
}

// ---- the writer's thread ----------------------------------------------------

void DiaryWriter::take(Work& into) {
  if (queue_.drive) into.drive = std::move(queue_.drive);
  queue_.drive.reset();
  for (TrajectorySample& s : queue_.samples) into.samples.push_back(s);
  queue_.samples.clear();
  if (queue_.totals) into.totals = queue_.totals;
  queue_.totals.reset();
  for (auto& [id, e] : queue_.events) into.events[id] = std::move(e);  // the newer version wins
  queue_.events.clear();
  for (QueuedClip& c : queue_.clips) into.clips.push_back(std::move(c));
  queue_.clips.clear();
  for (Gap& g : queue_.gaps) into.gaps.push_back(std::move(g));
  queue_.gaps.clear();
  into.commit = into.commit || queue_.commit;
  queue_.commit = false;
}

void DiaryWriter::run() {
  Work work;  // taken from the queue, not written yet
  bool retrying = false;
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    if (retrying)
      wake_.wait_for(lock, options_.retry_interval, [&] { return stopping_; });
    else
      wake_.wait(lock, [&] { return work_ || stopping_; });
    const bool last = stopping_;
    take(work);
    std::size_t dropped = bound(work);
    const uint64_t taken = queued_;
    work_ = false;
    thread_ids_.clear();
    for (const auto& [id, e] : work.events) thread_ids_.insert(id);
    lock.unlock();
    if (dropped)
      notify({WriterNotice::What::Dropped, DiaryError::Kind::Other, false, "what waited for the diary", "", dropped});
    const bool ok = write(work);
    lock.lock();
    thread_ids_.clear();
    for (const auto& [id, e] : work.events) thread_ids_.insert(id);
    thread_samples_ = work.samples.size() + (diary_ ? diary_->pendingSamples() : 0);
    thread_clips_ = work.clips.size();
    thread_gaps_ = work.gaps.size();
    if (diary_) diary_dropped_ = diary_->droppedSamples();
    if (ok) written_ = taken;
    passes_++;
    hopeless_ = !ok && last_failure_ != DiaryError::Kind::Io && last_failure_ != DiaryError::Kind::Busy;
    written_cv_.notify_all();
    retrying = !ok;
    if (last) break;
  }
  done_ = true;
  written_cv_.notify_all();
  lock.unlock();
  // Diary's destructor commits once more: in this thread too.
  diary_.reset();
}

void DiaryWriter::failed(const DiaryError& e, const char* doing) {
  last_failure_ = e.kind();
  if (failing_) return;
  failing_ = true;
  notify({WriterNotice::What::Failed, e.kind(), false, doing, e.what(), 0});
}

void DiaryWriter::succeeded() {
  if (!failing_) return;
  failing_ = false;
  notify({WriterNotice::What::Recovered, DiaryError::Kind::Other, false, "", "", 0});
}

bool DiaryWriter::ensureDiary() {
  if (diary_) return true;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (given_up_) return false;
  }
  try {
    diary_ = std::make_unique<Diary>(location_, Diary::Mode::ReadWrite, max_bytes_);
    succeeded();
    return true;
  } catch (const DiaryError& e) {
    if (!fatal(e.kind())) {
      failed(e, "the drive");
      return false;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      given_up_ = true;
    }
    notify({WriterNotice::What::Failed, e.kind(), true, "the drive", e.what(), 0});
    return false;
  }
}

bool DiaryWriter::write(Work& work) {
  const bool opened = ensureDiary();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (given_up_) {
      // Nothing of this drive can be written: what waits goes, and nothing is waited for.
      counts_.events_dropped += work.events.size();
      counts_.samples_dropped += work.samples.size();
      counts_.clips_dropped += work.clips.size();
      work = Work{};
      return true;
    }
  }
  return opened && writeOpen(work);
}

bool DiaryWriter::writeOpen(Work& work) {
  int64_t id = drive_id_.load();
  if (id == 0) {
    if (!work.drive) return true;  // nothing of a drive yet
    try {
      id = diary_->beginDrive(*work.drive);
      drive_id_ = id;
      work.drive.reset();
      succeeded();
    } catch (const DiaryError& e) {
      failed(e, "the drive");
      return false;
    }
  }
  // Into the Diary's buffer (kept there, bounded, while commits fail).
  for (const TrajectorySample& s : work.samples) diary_->addSample(id, s);
  work.samples.clear();
  if (work.totals) diary_->setTotals(id, *work.totals);
  work.totals.reset();

  while (!work.events.empty()) {
    auto it = work.events.begin();
    it->second.event.drive_id = id;
    const bool late = failing_;
    try {
      diary_->putEvent(it->second.event, it->second.actors);
      succeeded();
      if (late) {
        std::lock_guard<std::mutex> lock(mutex_);
        counts_.events_late++;
      }
      work.events.erase(it);
    } catch (const DiaryError& e) {
      if (e.kind() != DiaryError::Kind::Other) {
        failed(e, "an event");
        return false;
      }
      // The diary refuses this event (not a storage failure): it never goes in.
      notify({WriterNotice::What::Dropped, e.kind(), false, "an event", e.what(), 1});
      std::lock_guard<std::mutex> lock(mutex_);
      counts_.events_dropped++;
      work.events.erase(it);
    }
  }
  for (auto it = work.clips.begin(); it != work.clips.end();) {
    try {
      diary_->addClip(id, it->event_id, it->clip);
      succeeded();
      it = work.clips.erase(it);
    } catch (const DiaryError& e) {
      if (e.kind() != DiaryError::Kind::Other) {
        failed(e, "a clip");
        return false;
      }
      ++it;  // its event has not come yet
    }
  }
  while (!work.gaps.empty()) {
    Gap g = work.gaps.front();
    g.drive_id = id;
    try {
      diary_->addGap(g);
      succeeded();
      work.gaps.pop_front();
    } catch (const DiaryError& e) {
      if (e.kind() != DiaryError::Kind::Other) {
        failed(e, "a gap");
        return false;
      }
      notify({WriterNotice::What::Dropped, e.kind(), false, "a gap", e.what(), 1});
      work.gaps.pop_front();
    }
  }
  try {
    diary_->commit();
    work.commit = false;
    succeeded();
  } catch (const DiaryError& e) {
    failed(e, "the trajectory");
    return false;
  }
  return true;
}

}  // namespace ppd::diary
