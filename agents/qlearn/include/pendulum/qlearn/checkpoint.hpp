#pragma once
// The Q-table checkpoint: one binary file, written atomically (temporary file, fsync, rename).
//
//   "PQTABLE\n"                 8 bytes, magic
//   u32 format version (1)
//   u32 n, then n bytes         metadata, YAML: cells, progress counters, RNG state
//   u32 n, then n bytes         the configuration as used (YAML), so `eval` needs nothing else
//   u64 entries, then entries   float32 Q-values, index ((((x*Nxd+xd)*Nc+c)*Ns+s)*Nw+w)*3+a
//   u64 checksum                FNV-1a over the 64-bit words of everything after the magic
// Little-endian (x86-64 and the Raspberry Pi's aarch64 both are).
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "pendulum/qlearn/agent.hpp"

namespace pendulum::qlearn {

struct Checkpoint {
  std::array<int, kDims> cells{};
  std::string config_yaml;
  Progress progress;
  std::vector<float> table;
};

void write_checkpoint(const std::filesystem::path& path, const Agent& agent,
                      const std::string& config_yaml);

// Throws std::runtime_error naming the file for a missing, truncated or corrupted checkpoint.
Checkpoint read_checkpoint(const std::filesystem::path& path);

// Puts a checkpoint into an agent built from a configuration; refuses a different grid.
void restore(Agent& agent, Checkpoint&& checkpoint, const std::string& source);

}  // namespace pendulum::qlearn
