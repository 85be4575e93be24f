// A diary behind a gate, for the tests of what writes into a diary from a
// thread of its own: an SQLite diary whose every write waits while the gate
// is closed (a server that does not answer) or fails as Io while failures
// last (a server that is down); and the writer's notices, collected.
#pragma once

#include "ppd/diary/backend.hpp"
#include "ppd/diary/writer.hpp"

#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace ppd::test {

using namespace ppd::diary;

// Every write waits while the gate is closed, or fails as Io while `failures` last.
struct Gate {
  std::mutex m;
  std::condition_variable cv;
  bool open = true;
  int failures = 0;
  int writes = 0;  // calls that reached the diary
  void pass() {
    std::unique_lock<std::mutex> lock(m);
    cv.wait(lock, [&] { return open; });
    if (failures > 0) {
      failures--;
      throw DiaryError(DiaryError::Kind::Io, "the server went away");
    }
    writes++;
  }
  void set(bool o) {
    std::lock_guard<std::mutex> lock(m);
    open = o;
    cv.notify_all();
  }
};

class GatedBackend : public DiaryBackend {
 public:
  GatedBackend(const std::string& path, Gate& gate) : inner_(openSqlite(path, Diary::Mode::ReadWrite, 0)), gate_(gate) {}
  const std::string& name() const override { return inner_->name(); }
  int64_t beginDrive(const DriveInfo& info) override { return gate_.pass(), inner_->beginDrive(info); }
  void commit(const Pending& p) override { gate_.pass(), inner_->commit(p); }
  void putEvent(const Event& e, const std::vector<Track>& t, const Pending& p) override {
    gate_.pass(), inner_->putEvent(e, t, p);
  }
  void addClip(int64_t d, uint64_t e, const Clip& c) override { gate_.pass(), inner_->addClip(d, e, c); }
  void addGap(const Gap& g, const Pending& p) override { gate_.pass(), inner_->addGap(g, p); }
  int64_t putMark(const Mark& m) override { return inner_->putMark(m); }
  bool removeMark(int64_t d, uint64_t e) override { return inner_->removeMark(d, e); }
  bool removeMark(int64_t id) override { return inner_->removeMark(id); }
  std::vector<Drive> drives() const override { return inner_->drives(); }
  std::optional<Drive> drive(int64_t id) const override { return inner_->drive(id); }
  std::vector<Event> events(const EventFilter& f) const override { return inner_->events(f); }
  std::vector<TrajectorySample> trajectory(int64_t d) const override { return inner_->trajectory(d); }
  double odometerAt(int64_t d, double t) const override { return inner_->odometerAt(d, t); }
  std::vector<Track> tracks(int64_t d) const override { return inner_->tracks(d); }
  std::vector<Mark> marks(std::optional<int64_t> d) const override { return inner_->marks(d); }
  std::vector<Gap> gaps(std::optional<int64_t> d) const override { return inner_->gaps(d); }
  Summary summary(std::optional<int64_t> d) const override { return inner_->summary(d); }
  std::string check() const override { return inner_->check(); }
  int schemaVersion() const override { return inner_->schemaVersion(); }

 private:
  std::unique_ptr<DiaryBackend> inner_;
  Gate& gate_;
};

struct Notices {
  std::mutex m;
  std::vector<WriterNotice> got;
  DiaryWriter::Listener listener() {
    return [this](const WriterNotice& n) {
      std::lock_guard<std::mutex> lock(m);
      got.push_back(n);
    };
  }
  int count(WriterNotice::What w) {
    std::lock_guard<std::mutex> lock(m);
    int n = 0;
    for (const WriterNotice& x : got) n += x.what == w;
    return n;
  }
};

inline std::unique_ptr<Diary> gated(const std::string& path, Gate& gate) {
  return std::make_unique<Diary>(std::make_unique<GatedBackend>(path, gate));
}

}  // namespace ppd::test
