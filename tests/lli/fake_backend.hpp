#pragma once
// A scriptable backend for the daemon's rules: records writes, faults on demand, can behave like
// the rig (no lockstep, reset only from rest, resets that take several periods).
#include <vector>

#include "pendulum/lli/backend.hpp"

namespace pendulum::lli::testing {

class FakeBackend final : public Backend {
 public:
  explicit FakeBackend(bool rig_like = false, int reset_periods = 0) : reset_periods_(reset_periods) {
    info_.kind = rig_like ? "rig" : "twin";
    info_.description = "fake";
    info_.lockstep = !rig_like;
    info_.arbitrary_reset = !rig_like;
    info_.track_limit = rig_like ? 0.5 : info_.track_limit;
  }
  const BackendInfo& info() const override { return info_; }
  BackendState state() const override { return state_; }
  std::string fault_reason() const override { return state_ == BackendState::fault ? "limit switch" : ""; }
  Status activate() override {
    state_ = BackendState::active;
    remaining_reset_ = startup_periods;  // like the rig's homing: driven by reset_tick()
    return Status::success();
  }
  void deactivate() noexcept override { state_ = BackendState::inactive; held = 0.0; }
  Status clear_fault() override {
    if (fault_sticky) return Status::error(Status::Code::fault, "limit switch still pressed");
    state_ = BackendState::active;
    return Status::success();
  }
  Status start_reset(const ResetRequest& r, ResetProgress& progress, Sample& reached) override {
    if (state_ == BackendState::fault) {
      const Status s = clear_fault();
      if (!s.ok()) return s;
    }
    sample.state = r.kind == ResetRequest::Kind::state ? r.start : sim::State{};
    reached = sample;
    remaining_reset_ = reset_periods_;
    progress = remaining_reset_ > 0 ? ResetProgress::in_progress : ResetProgress::done;
    return Status::success();
  }
  ResetProgress reset_tick(const Sample&, double& voltage) noexcept override {
    voltage = 1.5;  // the backend's own re-centring command
    return --remaining_reset_ > 0 ? ResetProgress::in_progress : ResetProgress::done;
  }
  const char* reset_phase() const noexcept override {
    return remaining_reset_ > 0 ? "homing: fake" : nullptr;
  }
  bool poll_external_command(ExternalCommand& out) noexcept override {
    if (external.serial == 0) return false;
    out = external;
    return true;
  }
  Sample read(const Tick& tick) noexcept override {
    reads.push_back(tick);
    if (fault_next_read) {
      state_ = BackendState::fault;
      fault_next_read = false;
    }
    return sample;  // the fake does not move unless the test moves it
  }
  void write(double voltage) noexcept override {
    held = state_ == BackendState::active ? voltage : 0.0;
    writes.push_back(held);
  }

  Sample sample{};
  double held = 0.0;
  bool fault_next_read = false;
  bool fault_sticky = false;
  int startup_periods = 0;      // set before the Daemon activates it
  ExternalCommand external{};   // serial 0: none
  std::vector<Tick> reads;
  std::vector<double> writes;

 private:
  BackendInfo info_;
  BackendState state_ = BackendState::inactive;
  int reset_periods_;
  int remaining_reset_ = 0;
};

}  // namespace pendulum::lli::testing
