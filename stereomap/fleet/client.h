#pragma once
// One place that makes a libmosquitto client from our options: the broker, credentials, TLS.
// The publisher and the master share it; nothing else in stereomap touches libmosquitto.

#include <filesystem>
#include <memory>
#include <string>

#include "stereomap/core/status.h"
#include "stereomap/fleet/messages.h"

struct mosquitto;

namespace stereomap::fleet {

struct ClientOptions {
  BrokerAddress broker;
  std::string client_id;       ///< fixed for a persistent session (the master's)
  bool clean_session = true;   ///< false: the broker keeps our subscriptions and queue
  std::string user;            ///< empty: no username/password
  std::string password;
  std::filesystem::path cafile;  ///< TLS: the CA that signed the broker's certificate
  int keepalive_s = 10;        ///< a dead link is noticed within 1.5× this
  int reconnect_delay_s = 1;   ///< first retry after a lost link; doubles up to 4 s
};

struct MosquittoDeleter {
  void operator()(mosquitto* m) const;
};
using MosquittoPtr = std::unique_ptr<mosquitto, MosquittoDeleter>;

/// A client with `userdata` for its callbacks, credentials and TLS set; not connected yet.
/// mosquitto_lib_init() is called once per process, here.
[[nodiscard]] Expected<MosquittoPtr> make_client(const ClientOptions& options, void* userdata);

/// libmosquitto's text for a return code (and errno's for MOSQ_ERR_ERRNO).
std::string mqtt_error_text(int rc);

/// `HOST:PORT` for messages.
std::string broker_text(const BrokerAddress& broker);

/// The first line of a password file (`--password-file`), without its line end; errors name
/// the file. A password on the command line would show in `ps`.
[[nodiscard]] Expected<std::string> read_password_file(const std::filesystem::path& path);

}  // namespace stereomap::fleet
