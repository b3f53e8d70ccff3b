#include <catch2/catch.hpp>

#include <cstdint>
#include <random>

#include "pendulum/lli/hw/fake_io.hpp"
#include "pendulum/lli/hw/quadrature.hpp"

using namespace pendulum::lli::hw;

TEST_CASE("rig: every legal transition counts one step in its direction", "[quadrature]") {
  // Forward Gray sequence (bit 0 = A): 00 01 11 10.
  const std::uint8_t seq[4] = {0b00, 0b01, 0b11, 0b10};
  for (int start = 0; start < 4; ++start) {
    QuadratureDecoder fwd(seq[start]);
    fwd.on_state(seq[(start + 1) % 4]);
    CHECK(fwd.count() == 1);
    QuadratureDecoder back(seq[start]);
    back.on_state(seq[(start + 3) % 4]);
    CHECK(back.count() == -1);
    CHECK(fwd.illegal() + back.illegal() + fwd.redundant() + back.redundant() == 0);
  }
}

TEST_CASE("rig: full revolutions both ways return to the start", "[quadrature]") {
  QuadratureDecoder d(0);
  for (int i = 1; i <= 2400; ++i) d.on_state(QuadratureDecoder::gray(i));
  CHECK(d.count() == 2400);
  for (int i = 2399; i >= -1200; --i) d.on_state(QuadratureDecoder::gray(i));
  CHECK(d.count() == -1200);
  CHECK(d.illegal() == 0);
}

TEST_CASE("rig: illegal two-bit jumps are counted and do not move the count", "[quadrature]") {
  const std::uint8_t pairs[4][2] = {{0b00, 0b11}, {0b11, 0b00}, {0b01, 0b10}, {0b10, 0b01}};
  for (auto& p : pairs) {
    QuadratureDecoder d(p[0]);
    d.on_state(p[1]);
    CHECK(d.count() == 0);
    CHECK(d.illegal() == 1);
    CHECK(d.state() == p[1]);  // re-synchronised to what the lines show now
  }
}

TEST_CASE("rig: edges: per-line events decode - a repeated level is a lost edge", "[quadrature]") {
  QuadratureDecoder d(0);
  // Forward: A up, B up, A down, B down.
  d.on_edge(0, true);
  d.on_edge(1, true);
  d.on_edge(0, false);
  d.on_edge(1, false);
  CHECK(d.count() == 4);
  d.on_edge(1, false);  // B "falls" again: an edge was lost in between
  CHECK(d.redundant() == 1);
  CHECK(d.count() == 4);
}

TEST_CASE("rig: high edge rates: a million random-walk edges through the Encoder", "[quadrature]") {
  FakeEdgeSource src;
  src.initial = QuadratureDecoder::gray(0);
  Encoder enc(src);
  std::mt19937_64 rng(7);
  std::int64_t truth = 0;
  std::int64_t t = 0;
  for (int batch = 0; batch < 100; ++batch) {
    for (int i = 0; i < 10000; ++i) {
      const std::uint8_t before = QuadratureDecoder::gray(truth);
      truth += (rng() & 1) ? 1 : -1;
      const std::uint8_t after = QuadratureDecoder::gray(truth);
      const std::uint8_t changed = before ^ after;
      src.pending.push_back({t += 500, static_cast<std::uint8_t>(changed == 1 ? 0 : 1),
                             (after & changed) != 0});  // 2 MHz edge rate
    }
    enc.poll();
  }
  const EncoderReading r = enc.read();
  CHECK(r.count == truth);
  CHECK(r.edges == 1'000'000);
  CHECK(r.healthy());
}

TEST_CASE("rig: the decoding thread keeps up and stops", "[quadrature]") {
  FakeEdgeSource src;  // not thread-safe, so fill before starting
  for (int i = 1; i <= 5000; ++i) {
    const std::uint8_t before = QuadratureDecoder::gray(i - 1), after = QuadratureDecoder::gray(i);
    const std::uint8_t changed = before ^ after;
    src.pending.push_back({i, static_cast<std::uint8_t>(changed == 1 ? 0 : 1), (after & changed) != 0});
  }
  Encoder enc(src);
  enc.start_thread();
  enc.stop_thread();  // joins after at least one drain
  enc.poll();         // and the loop can drain the rest itself
  CHECK(enc.read().count == 5000);
}

#include "pendulum/lli/hw/edge_merge.hpp"

TEST_CASE("rig: edge merger: per-line batches come out in time order, newer than the cut held", "[quadrature]") {
  EdgeMerger m;
  // Forward motion A+, B+, A-, B-, A+ at t = 10, 20, 30, 40, 50, delivered line by line.
  for (auto e : {EdgeEvent{10, 0, true}, EdgeEvent{30, 0, false}, EdgeEvent{50, 0, true}}) REQUIRE(m.push(e));
  for (auto e : {EdgeEvent{20, 1, true}, EdgeEvent{40, 1, false}}) REQUIRE(m.push(e));
  std::array<EdgeEvent, 8> out{};
  const std::size_t n = m.pop_until(45, out);
  REQUIRE(n == 4);
  QuadratureDecoder d(0);
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) CHECK(out[i - 1].t_ns < out[i].t_ns);
    d.on_edge(out[i].line, out[i].level);
  }
  CHECK(d.count() == 4);
  CHECK(d.redundant() == 0);
  CHECK(m.pending() == 1);  // t = 50 waits: an older B edge could still be on its way
  CHECK(m.pop_until(100, out) == 1);
  CHECK(out[0].t_ns == 50);
}

TEST_CASE("rig: edge merger: a full line queue refuses events", "[quadrature]") {
  EdgeMerger m;
  for (std::size_t i = 0; i < EdgeMerger::kCapacity; ++i) REQUIRE(m.push({std::int64_t(i), 0, i % 2 == 0}));
  CHECK_FALSE(m.push({1000, 0, true}));
  CHECK(m.push({1000, 1, true}));  // the other line has its own room
}
