// `pendulum-lli keygen keys/server` as its help and the README show it, in a folder that does not
// exist yet.
#include <catch2/catch.hpp>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>

#include "pendulum/lli/security.hpp"

namespace fs = std::filesystem;
using namespace pendulum::lli;

TEST_CASE("lli: keygen creates a missing key folder, owner-only, and the pair reads back") {
  const fs::path base = fs::temp_directory_path() / ("pendulum-keygen-" + std::to_string(::getpid()));
  fs::remove_all(base);
  const fs::path prefix = base / "keys" / "server";
  const auto keys = generate_curve_key_pair();
  write_key_pair(prefix.string(), keys, false);
  REQUIRE(fs::exists(prefix.string() + ".key"));
  REQUIRE(fs::exists(prefix.string() + ".pub"));
  struct stat st {};
  REQUIRE(::stat((base / "keys").c_str(), &st) == 0);
  CHECK((st.st_mode & 077) == 0);
  const auto back = read_key_pair_file(prefix.string() + ".key");
  CHECK(back.public_key == keys.public_key);
  CHECK(back.secret_key == keys.secret_key);
  CHECK(read_public_key_file(prefix.string() + ".pub") == keys.public_key);
  CHECK_THROWS_WITH(write_key_pair(prefix.string(), keys, false), Catch::Contains("exists"));
  CHECK_THROWS_WITH(write_key_pair((base / "keys/").string(), keys, false), Catch::Contains("prefix"));
  fs::remove_all(base);
}
