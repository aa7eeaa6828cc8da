#include "stereomap/fleet/client.h"

#include <mosquitto.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <mutex>

#include "stereomap/core/files.h"

namespace stereomap::fleet {

void MosquittoDeleter::operator()(mosquitto* m) const { mosquitto_destroy(m); }

std::string mqtt_error_text(int rc) {
  if (rc == MOSQ_ERR_ERRNO) return std::strerror(errno);
  return mosquitto_strerror(rc);
}

std::string broker_text(const BrokerAddress& broker) {
  return broker.host + ":" + std::to_string(broker.port);
}

Expected<MosquittoPtr> make_client(const ClientOptions& o, void* userdata) {
  static std::once_flag once;
  std::call_once(once, [] {
    mosquitto_lib_init();
    std::atexit([] { mosquitto_lib_cleanup(); });
  });
  MosquittoPtr m(mosquitto_new(o.client_id.empty() ? nullptr : o.client_id.c_str(),
                               o.clean_session, userdata));
  if (!m) return Status::error("cannot make an MQTT client: " + std::string(std::strerror(errno)));
  mosquitto_int_option(m.get(), MOSQ_OPT_PROTOCOL_VERSION, MQTT_PROTOCOL_V311);
  // Frames are small and latency counts: no Nagle delay.
  mosquitto_int_option(m.get(), MOSQ_OPT_TCP_NODELAY, 1);
  mosquitto_reconnect_delay_set(m.get(), static_cast<unsigned>(o.reconnect_delay_s), 4, true);
  if (!o.user.empty()) {
    const int rc = mosquitto_username_pw_set(m.get(), o.user.c_str(), o.password.c_str());
    if (rc != MOSQ_ERR_SUCCESS) return Status::error("--user: " + mqtt_error_text(rc));
  }
  if (o.broker.tls || !o.cafile.empty()) {
    if (o.cafile.empty()) {
      return Status::error("mqtts://" + broker_text(o.broker) + ": TLS needs --cafile");
    }
    STEREOMAP_RETURN_IF_ERROR(check_regular_file(o.cafile));
    const int rc = mosquitto_tls_set(m.get(), o.cafile.c_str(), nullptr, nullptr, nullptr, nullptr);
    if (rc != MOSQ_ERR_SUCCESS) {
      return Status::error(o.cafile.string() + ": cannot use as a CA file: " + mqtt_error_text(rc));
    }
  }
  return m;
}

Expected<std::string> read_password_file(const std::filesystem::path& path) {
  auto bytes = read_file(path);
  if (!bytes) return bytes.status();
  std::string line = bytes->substr(0, bytes->find('\n'));
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line.empty()) return Status::error(path.string() + ": the first line (the password) is empty");
  return line;
}

}  // namespace stereomap::fleet
