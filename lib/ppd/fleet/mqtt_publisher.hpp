// Sends an Outbox's messages to an MQTT broker (libmosquitto, MQTT 3.1.1,
// QoS 1), one at a time and in order: the next is published only once the
// broker has acknowledged the one before, so a reconnection can repeat the
// last message but never reorder two. The connection, its retries and the
// sending run on libmosquitto's own thread: nothing here ever waits for the
// network on the caller's thread.
//
// `status_topic` carries "online", retained, while connected, and
// "offline" retained when the publisher closes, or from the broker (the
// client's will) when the connection is lost without a goodbye.
#pragma once

#include "ppd/fleet/outbox.hpp"

#include <cstdint>
#include <functional>
#include <mutex>
#include <string>

struct mosquitto;

namespace ppd::fleet {

struct MqttSettings {
  std::string host = "localhost";
  int port = 1883;
  std::string client_id;      // "" : libmosquitto makes one
  std::string username, password;
  std::string ca_file, cert_file, key_file;  // TLS when ca_file is set
  int keepalive = 30;         // s
  int qos = 1;
  std::string status_topic;   // "" : no status messages
};

class MqttError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class MqttPublisher {
 public:
  // Called on the network thread when the connection comes or goes
  // (true: connected), with a reason when it goes.
  using StateCallback = std::function<void(bool connected, const std::string& why)>;

  // Starts connecting at once (and again after every loss, 1 s to 30 s
  // apart). Throws MqttError for settings the library refuses.
  MqttPublisher(const MqttSettings& settings, Outbox& outbox, StateCallback on_state = nullptr);
  // Says "offline" when connected and stops the network thread.
  ~MqttPublisher();
  MqttPublisher(const MqttPublisher&) = delete;
  MqttPublisher& operator=(const MqttPublisher&) = delete;

  // A message was pushed to the outbox: send it when nothing is in flight.
  void wake();
  bool connected() const;
  // Waits up to `timeout_ms` for the outbox to empty (while connected);
  // true when it did. For a clean stop, never for the stream.
  bool drain(int timeout_ms);

 private:
  static void onConnect(mosquitto*, void* self, int rc);
  static void onDisconnect(mosquitto*, void* self, int rc);
  static void onPublish(mosquitto*, void* self, int mid);
  void sendNextLocked();

  MqttSettings settings_;
  Outbox& outbox_;
  StateCallback on_state_;
  mosquitto* mosq_ = nullptr;
  // Recursive: libmosquitto may call back (onPublish) from inside a
  // publish made on its own thread while this is held.
  mutable std::recursive_mutex mutex_;
  bool connected_ = false;
  int inflight_mid_ = -1;         // the message the broker has not acknowledged yet
  std::uint64_t inflight_seq_ = 0;
};

}  // namespace ppd::fleet
