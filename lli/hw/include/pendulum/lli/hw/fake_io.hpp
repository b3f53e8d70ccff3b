#pragma once
// In-memory pins for tests: they record what was written so a test can assert the level a pin was
// left at and the order of writes (e.g. "enable went low before the PWM was touched").
#include <algorithm>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "pendulum/lli/hw/io.hpp"

namespace pendulum::lli::hw {

// A shared, ordered journal of writes across fake pins.
struct IoJournal {
  std::vector<std::string> entries;
  void add(std::string e) { entries.push_back(std::move(e)); }
};

class FakeDigitalIn final : public DigitalIn {
 public:
  bool read() override { return value; }
  bool value = false;
};

class FakeDigitalOut final : public DigitalOut {
 public:
  explicit FakeDigitalOut(std::string name = "out", bool initial = true, IoJournal* journal = nullptr)
      : name_(std::move(name)), level_(initial), journal_(journal) {}
  void write(bool high) override {
    level_ = high;
    ++writes_;
    if (journal_) journal_->add(name_ + "=" + (high ? "1" : "0"));
  }
  bool level() const override { return level_; }
  int writes() const { return writes_; }

 private:
  std::string name_;
  bool level_;  // starts high so a test notices if start-up forgot to drive it low
  int writes_ = 0;
  IoJournal* journal_;
};

class FakePwm final : public PwmOut {
 public:
  explicit FakePwm(IoJournal* journal = nullptr) : journal_(journal) {}
  void set_duty(double f) override {
    duty_ = std::clamp(f, 0.0, 1.0);
    if (journal_) journal_->add("duty=" + std::to_string(duty_));
  }
  double duty() const override { return duty_; }
  void set_enabled(bool on) override {
    enabled_ = on;
    if (journal_) journal_->add(std::string("pwm_enable=") + (on ? "1" : "0"));
  }
  bool enabled() const override { return enabled_; }

 private:
  double duty_ = 0.5;  // deliberately not 0 at construction, like an unknown pin state
  bool enabled_ = true;
  IoJournal* journal_;
};

// An edge source fed by the test.
class FakeEdgeSource final : public EdgeSource {
 public:
  std::uint8_t levels() override { return initial; }
  std::size_t read_edges(std::span<EdgeEvent> out) override {
    std::size_t n = 0;
    while (n < out.size() && !pending.empty()) {
      out[n++] = pending.front();
      pending.pop_front();
    }
    return n;
  }
  bool wait_edges(std::int64_t) override { return !pending.empty(); }
  std::uint64_t dropped() const override { return dropped_count; }

  std::uint8_t initial = 0;
  std::deque<EdgeEvent> pending;
  std::uint64_t dropped_count = 0;
};

}  // namespace pendulum::lli::hw
