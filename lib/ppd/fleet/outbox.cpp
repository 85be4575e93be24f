#include "ppd/fleet/outbox.hpp"

#include "ppd/json.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>

namespace ppd::fleet {

namespace {

std::string lineFor(const OutboxMessage& m) {
  Json j = Json::object();
  j["seq"] = (unsigned long long)m.seq;
  j["topic"] = m.topic;
  j["payload"] = m.payload;
  if (m.retain) j["retain"] = true;
  return j.dump() + "\n";
}

std::string ackLine(std::uint64_t seq) {
  Json j = Json::object();
  j["ack"] = (unsigned long long)seq;
  return j.dump() + "\n";
}

}  // namespace

Outbox::Outbox(std::string spool, std::size_t capacity) : spool_(std::move(spool)), capacity_(capacity) {
  if (capacity_ == 0) throw OutboxError("an outbox holds at least one message");
  if (spool_.empty()) return;
  // Replay: every message made, less those acknowledged. A last line cut
  // short by a crash is the only damage a journal can have; it is skipped.
  std::map<std::uint64_t, OutboxMessage> made;
  std::uint64_t acked = 0, last = 0;
  {
    std::ifstream in(spool_);
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      try {
        const Json j = Json::parse(line);
        if (const Json* a = j.find("ack")) {
          acked = std::max(acked, std::uint64_t(a->asNumber()));
        } else {
          OutboxMessage m;
          m.seq = std::uint64_t(j.find("seq")->asNumber());
          m.topic = j.find("topic")->asString();
          m.payload = j.find("payload")->asString();
          const Json* r = j.find("retain");
          m.retain = r && r->isBool() && r->asBool();
          last = std::max(last, m.seq);
          made[m.seq] = std::move(m);
        }
      } catch (const std::exception&) {
        // A torn last line (or anything else unreadable): not a message.
      }
    }
  }
  for (auto& [seq, m] : made)
    if (seq > acked) pending_.push_back(std::move(m));
  while (pending_.size() > capacity_) {
    pending_.pop_front();
    dropped_++;
  }
  next_seq_ = std::max(last, acked) + 1;
  compact();
}

Outbox::~Outbox() {
  if (journal_) std::fclose(journal_);
}

void Outbox::append(const std::string& line, bool sync) {
  if (!journal_) return;
  // A message is on the disk before push returns: a power cut loses none
  // the car made (they are events, a few a minute). An acknowledgement
  // lost that way only sends one message again, so it is not waited for.
  if (std::fwrite(line.data(), 1, line.size(), journal_) != line.size() || std::fflush(journal_) != 0 ||
      (sync && fdatasync(fileno(journal_)) != 0))
    throw OutboxError("cannot write the outbox spool " + spool_ + ": " + std::strerror(errno));
  journal_lines_++;
}

// The journal rewritten as the messages still to send (to a new file,
// renamed over the old one: a crash leaves one or the other whole).
void Outbox::compact() {
  if (spool_.empty()) return;
  if (journal_) std::fclose(journal_);
  journal_ = nullptr;
  const std::string tmp = spool_ + ".new";
  {
    std::FILE* f = std::fopen(tmp.c_str(), "w");
    if (!f) throw OutboxError("cannot write the outbox spool " + tmp + ": " + std::strerror(errno));
    bool ok = true;
    // The sequence goes on from where it was even when nothing is pending.
    if (pending_.empty() && next_seq_ > 1) {
      const std::string a = ackLine(next_seq_ - 1);
      ok = std::fwrite(a.data(), 1, a.size(), f) == a.size();
    }
    for (const OutboxMessage& m : pending_) {
      const std::string l = lineFor(m);
      ok = ok && std::fwrite(l.data(), 1, l.size(), f) == l.size();
    }
    ok = ok && std::fflush(f) == 0 && fdatasync(fileno(f)) == 0;
    std::fclose(f);
    if (!ok || std::rename(tmp.c_str(), spool_.c_str()) != 0) {
      std::remove(tmp.c_str());
      throw OutboxError("cannot write the outbox spool " + spool_ + ": " + std::strerror(errno));
    }
  }
  journal_ = std::fopen(spool_.c_str(), "a");
  if (!journal_) throw OutboxError("cannot open the outbox spool " + spool_ + ": " + std::strerror(errno));
  journal_lines_ = pending_.size();
}

std::uint64_t Outbox::push(std::string topic, std::string payload, bool retain) {
  std::lock_guard<std::mutex> lock(mutex_);
  OutboxMessage m;
  m.seq = next_seq_++;
  m.topic = std::move(topic);
  m.payload = std::move(payload);
  m.retain = retain;
  append(lineFor(m), true);
  pending_.push_back(std::move(m));
  if (pending_.size() > capacity_) {
    pending_.pop_front();
    dropped_++;
  }
  if (journal_lines_ > 2 * capacity_ + 64) compact();
  return next_seq_ - 1;
}

std::optional<OutboxMessage> Outbox::front() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (pending_.empty()) return std::nullopt;
  return pending_.front();
}

void Outbox::acknowledge(std::uint64_t seq) {
  std::lock_guard<std::mutex> lock(mutex_);
  bool any = false;
  while (!pending_.empty() && pending_.front().seq <= seq) {
    pending_.pop_front();
    any = true;
  }
  if (!any) return;
  append(ackLine(seq), false);
  // Mostly acknowledged: rewrite, so the journal stays the size of what is pending.
  if (journal_lines_ > 4 * pending_.size() + 256) compact();
}

std::size_t Outbox::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return pending_.size();
}

std::uint64_t Outbox::dropped() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return dropped_;
}

std::uint64_t Outbox::nextSeq() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return next_seq_;
}

}  // namespace ppd::fleet
