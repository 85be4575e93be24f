// The messages a car has still to send to the fleet's broker, in the order
// they were made. A message leaves the outbox only when the broker has
// acknowledged it (MQTT QoS 1's PUBACK), so a broker that is down, a network
// that drops, or a recorder that is stopped and started again loses
// nothing: with a spool file the outbox survives the process.
//
// The spool is an append-only journal of JSON lines, one per message made
// and one per message acknowledged; it is replayed when the outbox opens
// and rewritten with what is still to send once most of it is acknowledged.
// Bounded: past `capacity` messages the oldest is dropped (and counted), as
// a dashcam's loop recording does, so a car away from its depot for weeks
// cannot fill its disk.
#pragma once

#include <cstdint>
#include <cstdio>
#include <deque>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>

namespace ppd::fleet {

struct OutboxMessage {
  std::uint64_t seq = 0;  // 1, 2, ... in the order made; kept across restarts with a spool
  std::string topic;
  std::string payload;
  bool retain = false;
};

class OutboxError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Outbox {
 public:
  // `spool` "" keeps the messages in memory only. Throws OutboxError when
  // the spool cannot be opened or written.
  explicit Outbox(std::string spool = "", std::size_t capacity = 100000);
  ~Outbox();
  Outbox(const Outbox&) = delete;
  Outbox& operator=(const Outbox&) = delete;

  // Thread-safe: the streaming thread pushes, the network thread takes.
  std::uint64_t push(std::string topic, std::string payload, bool retain = false);
  std::optional<OutboxMessage> front() const;
  // The broker has `seq`: it and everything made before it are done.
  void acknowledge(std::uint64_t seq);

  std::size_t size() const;
  std::uint64_t dropped() const;   // by the capacity, since the outbox opened
  std::uint64_t nextSeq() const;
  const std::string& spool() const { return spool_; }

 private:
  void append(const std::string& line, bool sync);
  void compact();

  mutable std::mutex mutex_;
  std::string spool_;
  std::size_t capacity_;
  std::deque<OutboxMessage> pending_;
  std::uint64_t next_seq_ = 1, dropped_ = 0;
  std::size_t journal_lines_ = 0;
  std::FILE* journal_ = nullptr;
};

}  // namespace ppd::fleet
