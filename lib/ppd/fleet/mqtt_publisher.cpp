#include "ppd/fleet/mqtt_publisher.hpp"

#include <mosquitto.h>

#include <chrono>
#include <thread>

namespace ppd::fleet {

namespace {

// libmosquitto's global set-up, once for the process.
void initLibrary() {
  static const int once = [] { return mosquitto_lib_init(); }();
  (void)once;
}

std::string describe(int rc) { return mosquitto_strerror(rc); }

}  // namespace

MqttPublisher::MqttPublisher(const MqttSettings& settings, Outbox& outbox, StateCallback on_state)
    : settings_(settings), outbox_(outbox), on_state_(std::move(on_state)) {
  initLibrary();
  mosq_ = mosquitto_new(settings_.client_id.empty() ? nullptr : settings_.client_id.c_str(), true, this);
  if (!mosq_) throw MqttError("cannot make an MQTT client");
  auto check = [this](int rc, const char* doing) {
    if (rc == MOSQ_ERR_SUCCESS) return;
    mosquitto_destroy(mosq_);
    mosq_ = nullptr;
    throw MqttError(std::string(doing) + ": " + describe(rc));
  };
  mosquitto_connect_callback_set(mosq_, onConnect);
  mosquitto_disconnect_callback_set(mosq_, onDisconnect);
  mosquitto_publish_callback_set(mosq_, onPublish);
  // One message in flight: the order of the outbox is the order at the broker.
  check(mosquitto_max_inflight_messages_set(mosq_, 1), "MQTT in-flight window");
  check(mosquitto_reconnect_delay_set(mosq_, 1, 30, true), "MQTT reconnect delay");
  if (!settings_.username.empty())
    check(mosquitto_username_pw_set(mosq_, settings_.username.c_str(),
                                    settings_.password.empty() ? nullptr : settings_.password.c_str()),
          "MQTT user name");
  if (!settings_.ca_file.empty())
    check(mosquitto_tls_set(mosq_, settings_.ca_file.c_str(), nullptr,
                            settings_.cert_file.empty() ? nullptr : settings_.cert_file.c_str(),
                            settings_.key_file.empty() ? nullptr : settings_.key_file.c_str(), nullptr),
          "MQTT TLS files");
  if (!settings_.status_topic.empty())
    check(mosquitto_will_set(mosq_, settings_.status_topic.c_str(), 7, "offline", settings_.qos, true),
          "MQTT last will");
  check(mosquitto_loop_start(mosq_), "MQTT network thread");
  // A broker that is not there yet is no error: the network thread retries.
  const int rc = mosquitto_connect_async(mosq_, settings_.host.c_str(), settings_.port, settings_.keepalive);
  if (rc != MOSQ_ERR_SUCCESS && rc != MOSQ_ERR_ERRNO && rc != MOSQ_ERR_EAI && rc != MOSQ_ERR_CONN_REFUSED) {
    mosquitto_loop_stop(mosq_, true);
    check(rc, "MQTT connect");
  }
  if (rc != MOSQ_ERR_SUCCESS && on_state_) on_state_(false, describe(rc));
}

MqttPublisher::~MqttPublisher() {
  if (!mosq_) return;
  bool said_offline = false;
  {
    std::lock_guard<std::recursive_mutex> lock(mutex_);
    if (connected_ && !settings_.status_topic.empty()) {
      int mid = 0;
      said_offline = mosquitto_publish(mosq_, &mid, settings_.status_topic.c_str(), 7, "offline", settings_.qos,
                                       true) == MOSQ_ERR_SUCCESS;
    }
  }
  // A moment for the goodbye to leave (the disconnect would drop it).
  if (said_offline) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  mosquitto_disconnect(mosq_);
  mosquitto_loop_stop(mosq_, true);
  mosquitto_destroy(mosq_);
}

void MqttPublisher::onConnect(mosquitto* m, void* data, int rc) {
  auto* self = static_cast<MqttPublisher*>(data);
  if (rc != 0) {
    if (self->on_state_) self->on_state_(false, mosquitto_connack_string(rc));
    return;
  }
  {
    std::lock_guard<std::recursive_mutex> lock(self->mutex_);
    self->connected_ = true;
    self->inflight_mid_ = -1;  // whatever was in flight is sent again
    if (!self->settings_.status_topic.empty())
      mosquitto_publish(m, nullptr, self->settings_.status_topic.c_str(), 6, "online", self->settings_.qos, true);
    self->sendNextLocked();
  }
  if (self->on_state_) self->on_state_(true, "");
}

void MqttPublisher::onDisconnect(mosquitto*, void* data, int rc) {
  auto* self = static_cast<MqttPublisher*>(data);
  {
    std::lock_guard<std::recursive_mutex> lock(self->mutex_);
    self->connected_ = false;
    self->inflight_mid_ = -1;
  }
  if (self->on_state_ && rc != 0) self->on_state_(false, describe(rc));
}

void MqttPublisher::onPublish(mosquitto*, void* data, int mid) {
  auto* self = static_cast<MqttPublisher*>(data);
  std::lock_guard<std::recursive_mutex> lock(self->mutex_);
  if (mid != self->inflight_mid_) return;  // the status message, or one from before a reconnection
  self->outbox_.acknowledge(self->inflight_seq_);
  self->inflight_mid_ = -1;
  self->sendNextLocked();
}

void MqttPublisher::sendNextLocked() {
  if (!connected_ || inflight_mid_ >= 0) return;
  const std::optional<OutboxMessage> next = outbox_.front();
  if (!next) return;
  int mid = -1;
  const int rc = mosquitto_publish(mosq_, &mid, next->topic.c_str(), int(next->payload.size()),
                                   next->payload.data(), settings_.qos, next->retain);
  if (rc != MOSQ_ERR_SUCCESS) return;  // lost the connection meanwhile: sent again on the next one
  if (settings_.qos == 0) {
    // No acknowledgement at QoS 0: handed to the socket is done.
    outbox_.acknowledge(next->seq);
    sendNextLocked();
    return;
  }
  inflight_mid_ = mid;
  inflight_seq_ = next->seq;
}

void MqttPublisher::wake() {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  sendNextLocked();
}

bool MqttPublisher::connected() const {
  std::lock_guard<std::recursive_mutex> lock(mutex_);
  return connected_;
}

bool MqttPublisher::drain(int timeout_ms) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (outbox_.size() > 0) {
    if (std::chrono::steady_clock::now() >= until) return false;
    wake();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

}  // namespace ppd::fleet
