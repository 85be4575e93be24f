// A real MQTT broker for tests: Debian's mosquitto on a free port of
// 127.0.0.1 with a configuration in a temporary folder, and a subscriber
// (libmosquitto) that keeps every message it receives.
#pragma once

#include "child_process.hpp"

#include <mosquitto.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace ppd::test {

inline constexpr const char* kMosquitto = "/usr/sbin/mosquitto";

inline bool haveMosquitto() { return std::filesystem::exists(kMosquitto); }

inline bool portAccepts(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(uint16_t(port));
  sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const bool ok = connect(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0;
  close(fd);
  return ok;
}

class Broker {
 public:
  explicit Broker(const std::filesystem::path& dir, int port = freePort()) : dir_(dir), port_(port) {
    std::filesystem::create_directories(dir_);
    // Persistent: a subscriber's session and the messages queued for it
    // survive the broker's restart, as a fleet's broker keeps them.
    {
      std::ofstream conf(dir_ / "mosquitto.conf");
      conf << "listener " << port_ << " 127.0.0.1\nallow_anonymous true\n"
           << "persistence true\npersistence_location " << dir_.string() << "/\n";
      if (geteuid() == 0) conf << "user root\n";  // keep root: the folder is root's
    }
    start();
  }
  ~Broker() { stop(); }
  int port() const { return port_; }

  // Started again on the same port (a broker back after an outage).
  bool start() {
    child_ = spawn({kMosquitto, "-c", (dir_ / "mosquitto.conf").string()}, nullptr, dir_ / "mosquitto.log");
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (!portAccepts(port_)) {
      if (std::chrono::steady_clock::now() > until) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return true;
  }
  void stop() {
    if (child_.pid <= 0) return;
    kill(child_.pid, SIGTERM);
    waitChild(child_, 10);
  }

 private:
  std::filesystem::path dir_;
  int port_;
  Child child_;
};

struct Received {
  std::string topic, payload;
  bool retained = false;
};

class Subscriber {
 public:
  // With a `client_id`, a persistent session (clean session off): the
  // broker keeps the subscription and queues QoS 1 messages while this
  // subscriber is away (as when the broker restarts), and libmosquitto
  // reconnects it.
  Subscriber(int port, const std::string& pattern, const std::string& client_id = "") {
    mosquitto_lib_init();
    m_ = mosquitto_new(client_id.empty() ? nullptr : client_id.c_str(), client_id.empty(), this);
    mosquitto_message_callback_set(m_, [](mosquitto*, void* self, const mosquitto_message* msg) {
      auto* s = static_cast<Subscriber*>(self);
      std::lock_guard<std::mutex> lock(s->mutex_);
      s->received_.push_back({msg->topic, std::string(static_cast<const char*>(msg->payload), msg->payloadlen),
                              msg->retain});
    });
    pattern_ = pattern;
    mosquitto_connect_callback_set(m_, [](mosquitto* m, void* self, int rc) {
      if (rc == 0) mosquitto_subscribe(m, nullptr, static_cast<Subscriber*>(self)->pattern_.c_str(), 1);
    });
    mosquitto_subscribe_callback_set(m_, [](mosquitto*, void* self, int, int, const int*) {
      auto* s = static_cast<Subscriber*>(self);
      std::lock_guard<std::mutex> lock(s->mutex_);
      s->subscribed_ = true;
    });
    mosquitto_reconnect_delay_set(m_, 1, 2, false);
    mosquitto_connect(m_, "127.0.0.1", port, 30);
    mosquitto_loop_start(m_);
    // Subscribed before anything is published to it.
    waitFor([this](const auto&) { return subscribed(); }, 10);
  }
  ~Subscriber() {
    mosquitto_disconnect(m_);
    mosquitto_loop_stop(m_, true);
    mosquitto_destroy(m_);
  }
  bool subscribed() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return subscribed_;
  }
  std::vector<Received> received() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return received_;
  }
  // Until `pred(received())` holds or `timeout_s` passes.
  template <typename Pred>
  bool waitFor(Pred pred, double timeout_s) const {
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(int(timeout_s * 1000));
    while (!pred(received())) {
      if (std::chrono::steady_clock::now() > until) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return true;
  }

 private:
  mosquitto* m_ = nullptr;
  std::string pattern_;
  mutable std::mutex mutex_;
  std::vector<Received> received_;
  bool subscribed_ = false;
};

}  // namespace ppd::test
