#pragma once
// The byte format the daemon fuzzer reads, shared with the seed corpus generator so that seeds
// are valid programs. One input = a header byte, then records; each record is an opcode byte:
//   bits 0-1  which of 4 clients (ROUTER routing ids)
//   bit  2    that client's key is observe-only (Access::observe)
//   bits 4-7  the operation, below
// A request record continues with a 2-byte little-endian length and that many bytes (clipped to
// what is left), handed to Daemon::handle as one frame. Header byte: bit 0 real time, bit 1 a
// 10 ms twin actuation delay, bits 2-3 watchdog ticks - 1, bit 4 action noise.
#include <cstdint>
#include <string>

namespace pendulum::lli::fuzz {

enum Op : std::uint8_t {
  kRequest = 0,      // 0..9 all mean "request" so that most random opcodes exercise decoding
  kTick = 10,        // real time: tick(now, 1 + next byte % 4 periods)
  kDisconnect = 13,  // the client's connection closed
  kWait = 14,        // time passes: next byte x 10 ms (lease expiry)
  kMalformed = 15,   // a multi-frame message (reject_malformed) and a telemetry read
};

inline std::string header(bool real_time, bool delay = false, int watchdog_ticks = 2,
                          bool noise = false) {
  return std::string(1, char((real_time ? 1 : 0) | (delay ? 2 : 0) |
                             (((watchdog_ticks - 1) & 3) << 2) | (noise ? 16 : 0)));
}

inline std::string request(int client, const std::string& bytes, bool observe_only = false) {
  std::string r(1, char((client & 3) | (observe_only ? 4 : 0) | (kRequest << 4)));
  r += char(bytes.size() & 0xff);
  r += char((bytes.size() >> 8) & 0xff);
  return r + bytes;
}

inline std::string op(Op o, int client = 0, std::uint8_t argument = 0) {
  std::string r(1, char((client & 3) | (o << 4)));
  if (o == kTick || o == kWait) r += char(argument);
  return r;
}

}  // namespace pendulum::lli::fuzz
