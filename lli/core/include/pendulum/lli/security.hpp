#pragma once
// CURVE keys for pendulum-lli (ZeroMQ's CurveZMQ: encryption plus public-key authentication), the
// allowed-client key lists behind the daemon's ZAP handler, and the bind rule: plain TCP only on
// loopback unless the configuration explicitly accepts an insecure network.
//
// File formats (Z85 text, as zmq_curve_keypair makes them; `pendulum-lli keygen NAME` writes both):
//   NAME.key  "public = <40 chars>" and "secret = <40 chars>" lines, mode 0600; keep it secret
//   NAME.pub  "<40 chars> NAME": one line, appendable as is to an allowed-keys file
//   allowed-keys file: one "<40 chars> [name]" per line; a line starting with '#' that is not a key is a comment
#include <map>
#include <string>

#include "pendulum/lli/daemon.hpp"

namespace pendulum::lli {

struct CurveKeyPair {
  std::string public_key, secret_key;  // Z85, 40 characters each
};

struct AllowedKey {
  std::string name;  // from the keys file, for the log
  Access access = Access::control;
};

struct SecuritySettings {
  bool curve = false;
  std::string server_key_file;       // the daemon's own key pair (NAME.key)
  std::string controller_keys_file;  // may take the lease
  std::string observer_keys_file;    // may only observe
  bool allow_insecure_network = false;  // plain TCP on a non-loopback address (warned)
  CurveKeyPair server_keys;             // loaded by read_security
  std::map<std::string, AllowedKey> allowed;  // Z85 public key -> who
};

CurveKeyPair generate_curve_key_pair();
// Writes PREFIX.key (0600) and PREFIX.pub; refuses to overwrite unless `force`.
void write_key_pair(const std::string& prefix, const CurveKeyPair& keys, bool force);
CurveKeyPair read_key_pair_file(const std::string& file);     // throws ConfigError naming file
std::string read_public_key_file(const std::string& file);    // first key of a .pub / list
// Adds every key of `file` with `access`; a key listed twice (in either file) is refused.
void read_allowed_keys(const std::string& file, Access access, std::map<std::string, AllowedKey>& out);
bool valid_z85_key(const std::string& key);
// tcp:// on 127.0.0.0/8, localhost or [::1], and every ipc:// and inproc:// endpoint.
bool is_local_endpoint(const std::string& endpoint);

}  // namespace pendulum::lli
