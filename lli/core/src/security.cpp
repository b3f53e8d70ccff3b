#include "pendulum/lli/security.hpp"

#include <sys/stat.h>
#include <zmq.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "pendulum/lli/config.hpp"

namespace pendulum::lli {

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::ifstream open_or_explain(const std::string& file, const char* what) {
  std::ifstream in(file);
  if (!in) throw ConfigError(file + ": cannot read the " + what);
  return in;
}

}  // namespace

bool valid_z85_key(const std::string& key) {
  if (key.size() != 40) return false;
  std::uint8_t raw[32];
  return zmq_z85_decode(raw, key.c_str()) != nullptr;
}

CurveKeyPair generate_curve_key_pair() {
  if (!zmq_has("curve"))
    throw std::runtime_error("this libzmq was built without CURVE support (libsodium)");
  char pub[41], sec[41];
  if (zmq_curve_keypair(pub, sec) != 0)
    throw std::runtime_error(std::string("zmq_curve_keypair failed: ") + zmq_strerror(zmq_errno()));
  return {pub, sec};
}

void write_key_pair(const std::string& prefix, const CurveKeyPair& keys, bool force) {
  const std::string key_file = prefix + ".key", pub_file = prefix + ".pub";
  for (const auto& f : {key_file, pub_file})
    if (!force && std::filesystem::exists(f))
      throw std::runtime_error(f + " exists; refusing to overwrite a key (use --force)");
  const std::filesystem::path dir = std::filesystem::path(prefix).parent_path();
  const std::string name = std::filesystem::path(prefix).filename().string();
  if (name.empty()) throw std::runtime_error("'" + prefix + "': give a file prefix, e.g. keys/server");
  if (!dir.empty() && !std::filesystem::exists(dir)) {
    // A folder made for keys holds secrets: only its owner may list it.
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw std::runtime_error(dir.string() + ": cannot create the key folder: " + ec.message());
    std::filesystem::permissions(dir, std::filesystem::perms::owner_all, ec);
  }
  {
    // Created 0600 before anything secret is written into it.
    const std::string tmp = key_file + ".tmp";
    std::filesystem::remove(tmp);
    const mode_t old = ::umask(077);
    std::ofstream out(tmp);
    ::umask(old);
    out << "# pendulum-lli CURVE key pair '" << name << "' (Z85). SECRET: never share this file;\n"
        << "# give " << name << ".pub to the other side.\n"
        << "public = " << keys.public_key << "\nsecret = " << keys.secret_key << "\n";
    out.close();
    if (!out) throw std::runtime_error(tmp + ": cannot write the key file");
    std::filesystem::permissions(tmp, std::filesystem::perms::owner_read |
                                          std::filesystem::perms::owner_write);
    std::filesystem::rename(tmp, key_file);
  }
  std::ofstream pub(pub_file);
  pub << keys.public_key << " " << name << "\n";
  pub.close();
  if (!pub) throw std::runtime_error(pub_file + ": cannot write the public key file");
}

CurveKeyPair read_key_pair_file(const std::string& file) {
  auto in = open_or_explain(file, "CURVE key file");
  CurveKeyPair k;
  for (std::string line; std::getline(in, line);) {
    line = trim(line);
    if (line.empty() || line[0] == '#') continue;
    const auto eq = line.find('=');  // Z85 may contain '=', the key names do not
    if (eq == std::string::npos) continue;
    const std::string name = trim(line.substr(0, eq)), value = trim(line.substr(eq + 1));
    if (name == "public") k.public_key = value;
    else if (name == "secret") k.secret_key = value;
  }
  if (!valid_z85_key(k.public_key) || !valid_z85_key(k.secret_key))
    throw ConfigError(file + ": not a CURVE key pair file (expected 'public = <40 Z85 chars>' and "
                      "'secret = <40 Z85 chars>'; make one with 'pendulum-lli keygen')");
  struct stat st {};
  if (::stat(file.c_str(), &st) == 0 && (st.st_mode & 077) != 0)
    throw ConfigError(file + ": the secret key file is readable by others (chmod 600 it)");
  return k;
}

void read_allowed_keys(const std::string& file, Access access,
                       std::map<std::string, AllowedKey>& out) {
  auto in = open_or_explain(file, "allowed client keys file");
  int number = 0;
  for (std::string line; std::getline(in, line);) {
    ++number;
    line = trim(line);
    if (line.empty()) continue;
    std::istringstream words(line);
    std::string key, name;
    words >> key;
    // Z85 has '#' in its alphabet: a line is a comment only if it does not start with a key.
    if (line[0] == '#' && !valid_z85_key(key)) continue;
    std::getline(words, name);
    name = trim(name);
    if (!valid_z85_key(key))
      throw ConfigError(file + ":" + std::to_string(number) +
                        ": not a CURVE public key (40 Z85 characters, then an optional name)");
    if (out.count(key))
      throw ConfigError(file + ":" + std::to_string(number) + ": key '" + key +
                        "' is listed twice (a key is either a controller or an observer)");
    out[key] = {name.empty() ? key.substr(0, 8) : name, access};
  }
}

std::string read_public_key_file(const std::string& file) {
  std::map<std::string, AllowedKey> keys;
  read_allowed_keys(file, Access::control, keys);
  if (keys.size() != 1) throw ConfigError(file + ": expected exactly one CURVE public key");
  return keys.begin()->first;
}

bool is_local_endpoint(const std::string& endpoint) {
  if (endpoint.rfind("ipc://", 0) == 0 || endpoint.rfind("inproc://", 0) == 0) return true;
  if (endpoint.rfind("tcp://", 0) != 0) return false;
  std::string host = endpoint.substr(6);
  const auto colon = host.rfind(':');
  if (colon != std::string::npos) host = host.substr(0, colon);
  if (host == "localhost" || host == "[::1]" || host == "::1") return true;
  return host.rfind("127.", 0) == 0 && host.find_first_not_of("0123456789.", 4) == std::string::npos;
}

}  // namespace pendulum::lli
