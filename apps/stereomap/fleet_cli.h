#pragma once
// The broker options that `run --publish`, `master` and `fleet-sim` share: the URL, the
// username and the file holding the password, and the CA file for TLS (docs/fleet.md).

#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "stereomap/core/status.h"

#ifdef STEREOMAP_HAVE_MQTT
#include "stereomap/fleet/client.h"
#endif

namespace stereomap::cli {

struct BrokerArgs {
  std::string url;            ///< mqtt://HOST:PORT or mqtts://HOST:PORT
  std::string user;
  std::string password_file;
  std::string cafile;
};

/// Adds `--user`, `--password-file` and `--cafile` (the URL's own flag is the command's).
inline void add_broker_credentials(CLI::App& sub, BrokerArgs& a) {
  sub.add_option("--user", a.user, "Username at the broker (its ACL decides what it may publish)")
      ->type_name("NAME");
  sub.add_option("--password-file", a.password_file,
                 "File whose first line is the password (not on the command line: ps shows it)")
      ->type_name("FILE");
  sub.add_option("--cafile", a.cafile, "CA certificate (PEM) of the broker's TLS certificate")
      ->type_name("FILE");
}

#ifdef STEREOMAP_HAVE_MQTT
/// The client options of `a`; errors name `flag` (the URL's option) or the file.
inline Expected<fleet::ClientOptions> client_options(const BrokerArgs& a, const std::string& flag) {
  fleet::ClientOptions o;
  auto broker = fleet::parse_broker_url(a.url);
  if (!broker) return broker.status().with_context(flag);
  o.broker = *broker;
  o.user = a.user;
  if (!a.password_file.empty()) {
    if (a.user.empty()) return Status::error("--password-file needs --user");
    auto pw = fleet::read_password_file(a.password_file);
    if (!pw) return pw.status().with_context("--password-file");
    o.password = *pw;
  }
  o.cafile = a.cafile;
  return o;
}
#endif

/// The one line a build without libmosquitto gives for an MQTT option.
inline Status no_mqtt_support(const std::string& what) {
  return Status::error(what + ": this stereomap was built without MQTT support (install "
                       "libmosquitto-dev and build again; docs/fleet.md)");
}

}  // namespace stereomap::cli
