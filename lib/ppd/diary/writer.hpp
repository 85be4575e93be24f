// A drive's writes into a Diary from a thread of their own, so that whoever
// records the drive (ppddiarysink's streaming thread) never waits for the
// storage: a PostgreSQL server that does not answer, an SQLite file locked
// by another program. Each call takes a value, puts it in the writer's
// queue and returns; the writer's thread writes what is queued in the
// order it came, keeps what failed and retries it every `retry_interval`
// (the failure kinds a Diary keeps and retries: Io, Busy, Full, ...), and
// says so through a listener, once per run of failures (docs/fleet.md,
// "The sink's writer").
//
// One writer is one drive. The queue holds the latest version of each event
// (an update replaces the one waiting), the newest totals, and the samples,
// clips and gaps in order. Bounds: past `max_events` events waiting the
// oldest is dropped, past `max_samples` samples the oldest tenth; each told
// (Notice::What::Dropped). What was written is never touched again, so a
// bound hit loses only what had not reached the diary yet.
#pragma once

#include "ppd/diary/diary.hpp"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace ppd::diary {

struct WriterOptions {
  std::size_t max_events = 1000;
  std::size_t max_samples = Diary::kMaxPendingSamples;
  std::size_t max_clips = 256;  // clips waiting for their event to be stored
  std::chrono::milliseconds retry_interval{1000};
  // The owner has told a failure already (opening the diary): the next is
  // not told again, only the recovery.
  bool failing = false;
};

// What the writer's thread tells its owner (from that thread).
struct WriterNotice {
  enum class What {
    Failed,     // a write failed: kept and retried (`fatal`: the diary cannot be written, nothing more is tried)
    Recovered,  // a write succeeded after failures
    Dropped,    // a bound was hit, or the diary refused a row (Kind::Other): `count` rows lost
  };
  What what = What::Failed;
  DiaryError::Kind kind = DiaryError::Kind::Other;
  bool fatal = false;
  std::string doing;    // "the drive", "an event", "the trajectory", "a clip", "a gap"
  std::string message;  // the error's
  std::size_t count = 0;
};

struct WriterCounts {
  std::size_t events_waiting = 0, samples_waiting = 0, clips_waiting = 0, gaps_waiting = 0;
  uint64_t events_late = 0;       // written after a failure
  uint64_t events_dropped = 0, samples_dropped = 0, clips_dropped = 0;
};

class DiaryWriter {
 public:
  using Listener = std::function<void(const WriterNotice&)>;
  // Writes into `diary`; when it is null, opens `location` (max_bytes as
  // Diary's) in its thread, again at each retry: a first open that failed
  // for a reason that may pass (a server down, a lock held).
  DiaryWriter(std::unique_ptr<Diary> diary, std::string location, int64_t max_bytes, Listener listener,
              WriterOptions options = {});
  // finish(0): what is still queued is tried once more, then dropped.
  ~DiaryWriter();
  DiaryWriter(const DiaryWriter&) = delete;
  DiaryWriter& operator=(const DiaryWriter&) = delete;

  // --- all return at once ------------------------------------------------
  // The drive's row; the first call counts, later ones are ignored.
  void beginDrive(const DriveInfo& info);
  // Buffered until the next commit() or event (as Diary's).
  void addSample(const TrajectorySample& s);
  void setTotals(const DriveTotals& totals);
  // Inserted or updated by its id (its drive_id is the writer's drive).
  void putEvent(const Event& e, std::vector<Track> actor_tracks = {});
  // Waits in the queue until its event is stored.
  void addClip(uint64_t event_id, const Clip& clip);
  void addGap(const Gap& gap);
  // Writes the samples and totals so far.
  void commit();

  // --- waiting -----------------------------------------------------------
  // Until everything queued before the call is written (true), `timeout`
  // passed, interrupt() was called, or a write failed for a reason that
  // waiting does not mend (a full disk: not Io or Busy) (false). Clips
  // whose event never came do not count.
  bool drain(std::chrono::milliseconds timeout);
  // drain() returns at once until resume() (a flushing pipeline).
  void interrupt();
  void resume();
  // drain(timeout), then the thread ends; what is left stays in counts().
  void finish(std::chrono::milliseconds timeout);

  // The drive's row id; 0 until it is written.
  int64_t driveId() const { return drive_id_.load(); }
  WriterCounts counts() const;

 private:
  struct QueuedEvent {
    Event event;
    std::vector<Track> actors;
  };
  struct QueuedClip {
    uint64_t event_id;
    Clip clip;
  };
  // What is waiting, under mutex_ (in the queue) or the thread's own (being written).
  struct Work {
    std::optional<DriveInfo> drive;
    std::deque<TrajectorySample> samples;
    std::optional<DriveTotals> totals;
    std::map<uint64_t, QueuedEvent> events;  // by id: the order ppdevents numbers them
    std::deque<QueuedClip> clips;
    std::deque<Gap> gaps;
    bool commit = false;
  };

  void run();
  // Takes the queue's work into the thread's (newer versions win).
  void take(Work& into);
  // One pass over `work`; false when a write failed and must be retried.
  bool write(Work& work);
  bool writeOpen(Work& work);  // write() once the diary is open
  bool ensureDiary();
  void failed(const DiaryError& e, const char* doing);
  void succeeded();
  void notify(const WriterNotice& n);
  std::size_t bound(Work& w);  // the bounds of what waits; under mutex_

  std::unique_ptr<Diary> diary_;  // the thread's, once it runs
  const std::string location_;
  const int64_t max_bytes_;
  const Listener listener_;
  const WriterOptions options_;

  mutable std::mutex mutex_;
  std::condition_variable wake_, written_cv_;
  Work queue_;
  uint64_t queued_ = 0;   // calls so far
  uint64_t written_ = 0;  // calls whose writes are all done
  bool work_ = false;     // the thread has something to write now
  bool stopping_ = false;
  bool interrupted_ = false;
  bool given_up_ = false;  // the diary cannot be written: everything is dropped
  WriterCounts counts_;
  // What the thread holds, as of its last pass (for counts()).
  std::set<uint64_t> thread_ids_;
  std::size_t thread_samples_ = 0, thread_clips_ = 0, thread_gaps_ = 0;
  std::size_t diary_dropped_ = 0;  // samples the Diary's own buffer let go
  bool done_ = false;              // the thread has ended
  uint64_t passes_ = 0;            // the thread's passes over its work so far
  bool hopeless_ = false;          // the last failed for a reason waiting does not mend (a full disk)
  DiaryError::Kind last_failure_ = DiaryError::Kind::Other;  // the thread's

  std::atomic<int64_t> drive_id_{0};
  bool failing_ = false;  // the thread's
  bool drive_asked_ = false;
  std::thread thread_;
};

}  // namespace ppd::diary
