#include "pendulum/qlearn/checkpoint.hpp"

#include <fcntl.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include <fmt/format.h>

#include "pendulum/base/config.hpp"

namespace pendulum::qlearn {
namespace {

constexpr char kMagic[8] = {'P', 'Q', 'T', 'A', 'B', 'L', 'E', '\n'};
constexpr std::uint32_t kVersion = 1;

struct Fnv {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  std::uint64_t pending = 0;
  int pending_bytes = 0;
  void bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    std::size_t i = 0;
    while (i < n && pending_bytes != 0) push_byte(p[i++]);
    for (; i + 8 <= n; i += 8) {
      std::uint64_t w;
      std::memcpy(&w, p + i, 8);
      word(w);
    }
    while (i < n) push_byte(p[i++]);
  }
  std::uint64_t finish() {
    if (pending_bytes) word(pending);
    return h;
  }
  void word(std::uint64_t w) { h = (h ^ w) * 0x100000001b3ULL; }
  void push_byte(unsigned char b) {
    pending |= std::uint64_t(b) << (8 * pending_bytes);
    if (++pending_bytes == 8) {
      word(pending);
      pending = 0;
      pending_bytes = 0;
    }
  }
};

class AtomicFile {
 public:
  explicit AtomicFile(const std::filesystem::path& path) : path_(path), tmp_(path.string() + ".tmp") {
    fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd_ < 0) throw std::runtime_error(tmp_ + ": " + std::strerror(errno));
  }
  ~AtomicFile() {
    if (fd_ >= 0) {
      ::close(fd_);
      ::unlink(tmp_.c_str());
    }
  }
  void write(const void* data, std::size_t n, Fnv* sum) {
    if (sum) sum->bytes(data, n);
    const char* p = static_cast<const char*>(data);
    while (n > 0) {
      const ssize_t w = ::write(fd_, p, n);
      if (w < 0) {
        if (errno == EINTR) continue;
        throw std::runtime_error(tmp_ + ": " + std::strerror(errno));
      }
      p += w;
      n -= std::size_t(w);
    }
  }
  void commit() {
    if (::fsync(fd_) != 0 || ::close(fd_) != 0) {
      fd_ = -1;
      const int err = errno;
      ::unlink(tmp_.c_str());
      throw std::runtime_error(tmp_ + ": " + std::strerror(err));
    }
    fd_ = -1;
    if (::rename(tmp_.c_str(), path_.c_str()) != 0)
      throw std::runtime_error(path_.string() + ": " + std::strerror(errno));
  }

 private:
  std::filesystem::path path_;
  std::string tmp_;
  int fd_ = -1;
};

std::string metadata(const Agent& agent) {
  const Progress& p = agent.progress();
  std::string m = "cells: [";
  for (int d = 0; d < kDims; ++d) m += fmt::format("{}{}", d ? ", " : "", agent.grid().edge_count(d) + 1);
  m += "]\n";
  m += fmt::format("episode: {}\nsteps: {}\nwall_s: {}\n", p.episode, p.steps, p.wall_s);
  if (std::isfinite(p.best_score)) m += fmt::format("best_score: {}\n", p.best_score);
  if (std::isfinite(p.last_score)) m += fmt::format("last_score: {}\n", p.last_score);
  m += fmt::format("best_step: {}\nevaluations: {}\nlast_eval_step: {}\nnext_eval_step: {}\n",
                   p.best_step, p.evaluations, p.last_eval_step, p.next_eval_step);
  m += fmt::format("next_checkpoint_step: {}\nblock_return: {}\nblock_length: {}\nblock_episodes: {}\n",
                   p.next_checkpoint_step, p.block_return, p.block_length, p.block_episodes);
  m += fmt::format("learning_csv_bytes: {}\ninference_csv_bytes: {}\n", p.learning_csv_bytes,
                   p.inference_csv_bytes);
  m += fmt::format("rng: [{}, {}, {}, {}]\n", p.rng.s[0], p.rng.s[1], p.rng.s[2], p.rng.s[3]);
  // Episode k's plant is a function of (seed, k): the ranges are all a resume needs.
  const auto& r = agent.config().env.randomize;
  if (r.enabled()) m += fmt::format("randomize: \"{}\"\n", r.describe());
  return m;
}

}  // namespace

void write_checkpoint(const std::filesystem::path& path, const Agent& agent,
                      const std::string& config_yaml) {
  AtomicFile f(path);
  Fnv sum;
  f.write(kMagic, sizeof kMagic, nullptr);
  f.write(&kVersion, 4, &sum);
  const std::string meta = metadata(agent);
  for (const std::string* s : {&meta, &config_yaml}) {
    const auto n = std::uint32_t(s->size());
    f.write(&n, 4, &sum);
    f.write(s->data(), s->size(), &sum);
  }
  const std::uint64_t entries = agent.table().size();
  f.write(&entries, 8, &sum);
  f.write(agent.table().data(), entries * sizeof(float), &sum);
  const std::uint64_t checksum = sum.finish();
  f.write(&checksum, 8, nullptr);
  f.commit();
}

Checkpoint read_checkpoint(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw base::ConfigError(name + ": cannot open the checkpoint");
  auto fail = [&](const std::string& why) -> void {
    throw base::ConfigError(name + ": not a valid pendulum-qlearn checkpoint (" + why + ")");
  };
  Fnv sum;
  auto read = [&](void* data, std::size_t n, bool checked) {
    if (!in.read(static_cast<char*>(data), std::streamsize(n))) fail("truncated");
    if (checked) sum.bytes(data, n);
  };
  char magic[8];
  read(magic, 8, false);
  if (std::memcmp(magic, kMagic, 8) != 0) fail("wrong magic");
  std::uint32_t version = 0;
  read(&version, 4, true);
  if (version != kVersion) fail(fmt::format("format version {}, expected {}", version, kVersion));
  std::string texts[2];
  for (auto& t : texts) {
    std::uint32_t n = 0;
    read(&n, 4, true);
    if (n > (64u << 20)) fail("header too large");
    t.resize(n);
    read(t.data(), n, true);
  }
  Checkpoint c;
  c.config_yaml = texts[1];
  std::uint64_t entries = 0;
  read(&entries, 8, true);
  try {
    const YAML::Node m = YAML::Load(texts[0]);
    const auto cells = m["cells"].as<std::vector<int>>();
    if (cells.size() != std::size_t(kDims)) fail("cells");
    std::uint64_t states = 1;
    for (int d = 0; d < kDims; ++d) {
      c.cells[d] = cells[std::size_t(d)];
      if (c.cells[d] < 2) fail("cells");
      states *= std::uint64_t(c.cells[d]);
    }
    if (entries != states * kActions) fail("table size does not match its cells");
    Progress& p = c.progress;
    p.episode = m["episode"].as<std::uint64_t>();
    p.steps = m["steps"].as<std::uint64_t>();
    p.wall_s = m["wall_s"].as<double>();
    if (m["best_score"]) p.best_score = m["best_score"].as<double>();
    if (m["last_score"]) p.last_score = m["last_score"].as<double>();
    p.best_step = m["best_step"].as<std::uint64_t>();
    p.evaluations = m["evaluations"].as<std::uint64_t>();
    p.last_eval_step = m["last_eval_step"].as<std::uint64_t>();
    p.next_eval_step = m["next_eval_step"].as<std::uint64_t>();
    p.next_checkpoint_step = m["next_checkpoint_step"].as<std::uint64_t>();
    p.block_return = m["block_return"].as<double>();
    p.block_length = m["block_length"].as<std::uint64_t>();
    p.block_episodes = m["block_episodes"].as<std::uint64_t>();
    p.learning_csv_bytes = m["learning_csv_bytes"].as<std::uint64_t>();
    p.inference_csv_bytes = m["inference_csv_bytes"].as<std::uint64_t>();
    const auto rng = m["rng"].as<std::vector<std::uint64_t>>();
    if (rng.size() != 4) fail("rng");
    for (int i = 0; i < 4; ++i) p.rng.s[std::size_t(i)] = rng[std::size_t(i)];
  } catch (const YAML::Exception& e) {
    fail(std::string("metadata: ") + e.what());
  }
  c.table.resize(entries);
  read(c.table.data(), entries * sizeof(float), true);
  std::uint64_t checksum = 0;
  read(&checksum, 8, false);
  if (checksum != sum.finish()) fail("checksum mismatch");
  return c;
}

void restore(Agent& agent, Checkpoint&& c, const std::string& source) {
  for (int d = 0; d < kDims; ++d)
    if (c.cells[d] != agent.grid().edge_count(d) + 1)
      throw std::runtime_error(fmt::format(
          "{}: the checkpoint's grid has {} cells for {}, the configuration {} (qlearning.bins.{} = {})",
          source, c.cells[d], kDimNames[d], agent.grid().edge_count(d) + 1, kDimNames[d],
          agent.grid().edge_count(d)));
  agent.table() = std::move(c.table);
  agent.progress() = c.progress;
}

}  // namespace pendulum::qlearn
