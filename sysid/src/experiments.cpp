#include "pendulum/sysid/experiments.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <map>
#include <optional>
#include <stdexcept>

#include "pendulum/sysid/recording.hpp"
#include "pendulum/v1/lli.pb.h"

namespace pendulum::sysid {

namespace {
// s: about a period plus the rig's delay and tau, so that reversals overshoot D by little more
// than the braking distance.
constexpr double kLookAhead_s = 0.1;

void tell(const Say& say, const std::string& text) {
  if (say) say(text);
}

// The telemetry endpoint to connect to: a daemon bound to every interface reports
// "tcp://0.0.0.0:port"; connect to the host of the control endpoint instead.
std::string telemetry_endpoint(env::LliClient& client, const v1::Info& info) {
  std::string endpoint = info.telemetry_endpoint();
  const auto any = endpoint.find("0.0.0.0");
  if (any != std::string::npos) {
    const std::string& c = client.endpoint();
    const auto host_start = c.find("://") + 3, host_end = c.rfind(':');
    endpoint.replace(any, 7, c.substr(host_start, host_end - host_start));
  }
  return endpoint;
}

// Writes what the experiment's requests were answered with. In real time a reply can skip ticks
// (the client was late, and the watchdog may have zeroed the voltage meanwhile): those ticks are
// taken from the telemetry, which the daemon publishes from another thread and may deliver after
// later replies. So ticks wait in a buffer until the telemetry has passed them (or, at the end of
// a segment, for at most kCatchUpMs), then are written in order: the recording has every period
// the daemon published, and a gap only where it published nothing (missed deadlines).
class Recorder {
 public:
  Recorder(env::LliClient& client, const v1::Info& info, const std::filesystem::path& out,
           const std::string& experiment, const std::map<std::string, std::string>& notes)
      : writer_(out, experiment, info, notes) {
    if (!env::lockstep(info) && !info.telemetry_endpoint().empty()) {
      observer_.emplace(telemetry_endpoint(client, info));
      observer_->next(1000);  // a subscription takes a moment to reach the publisher
    }
  }
  ~Recorder() {
    try {
      finish_segment();
    } catch (...) {
    }
  }
  // The first write of a segment is its reset's reply; the others are ticks.
  void write(const v1::Observation& reply, int segment) {
    if (!observer_) {
      writer_.write(reply, segment);
      return;
    }
    if (segment != segment_) {
      finish_segment();
      segment_ = segment;
      reset_ = reply;
      telemetry_seen_ = 0;
      writer_.write(reply, segment);
      return;
    }
    ticks_[reply.sequence()] = reply;
    poll(0);
    flush(telemetry_seen_);
  }
  // Writes what is still buffered; returns the rows written.
  std::size_t finish() {
    finish_segment();
    return writer_.rows();
  }

 private:
  static constexpr int kCatchUpMs = 300;
  void poll(int timeout_ms) {
    while (auto o = observer_->next(timeout_ms)) {
      timeout_ms = 0;
      // Before this segment's reset, or the reset itself (a twin's reset is answered at once).
      if (o->sequence() < reset_.sequence() || o->timestamp_ns() == reset_.timestamp_ns()) continue;
      ticks_.try_emplace(o->sequence(), *o);
      telemetry_seen_ = std::max(telemetry_seen_, o->sequence());
    }
  }
  void flush(std::uint64_t up_to) {
    while (!ticks_.empty() && ticks_.begin()->first <= up_to) {
      writer_.write(ticks_.begin()->second, segment_);
      ticks_.erase(ticks_.begin());
    }
  }
  void finish_segment() {
    if (segment_ < 0 || ticks_.empty()) return;
    const std::uint64_t last = ticks_.rbegin()->first;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(kCatchUpMs);
    while (telemetry_seen_ < last && std::chrono::steady_clock::now() < deadline) poll(10);
    flush(last);
  }

  RecordingWriter writer_;
  std::optional<env::LliObserver> observer_;
  std::map<std::uint64_t, v1::Observation> ticks_;
  v1::Observation reset_;
  std::uint64_t telemetry_seen_ = 0;
  int segment_ = -1;
};

// One period at `v`, unless the plan's stop request (Ctrl-C) came: then the experiment ends here,
// its recording holding what was answered so far, and the caller's client releases the lease.
const v1::Observation& step(env::LliClient& client, const ExperimentPlan& plan, double v) {
  if (plan.stop && plan.stop()) throw Interrupted("interrupted");
  return client.step_voltage(v);
}

double step_distance(const ExperimentPlan& plan, const v1::Info& info) {
  if (plan.distance > 0.0) {
    if (info.soft_limit() > 0.0 && plan.distance > 0.8 * info.soft_limit())
      throw std::invalid_argument(fmt::format(
          "cart steps: distance {:.3f} m is beyond 0.8 x the daemon's soft limit ({:.3f} m)",
          plan.distance, info.soft_limit()));
    return plan.distance;
  }
  return std::min(0.15, 0.5 * info.soft_limit());
}
}  // namespace

std::size_t run_swing(env::LliClient& client, const ExperimentPlan& plan,
                      const std::filesystem::path& out, const Say& say) {
  const v1::Info info = client.hello();
  Recorder w(client, info, out, "swing", {{"swing_angle", fmt::format("{:.17g}", plan.swing_angle)}});
  const int periods = int(std::lround(plan.swing_seconds / info.dt()));
  if (info.arbitrary_reset()) {
    w.write(client.reset_to(sim::State{0.0, 0.0, plan.swing_angle, 0.0}), 0);
    for (int k = 0; k < periods; ++k) w.write(step(client, plan, 0.0), 0);
    return w.finish();
  }
  // The rig resets only from rest: the user lifts the pendulum and lets it go, the cart at 0 V
  // all the while (held by its belt and motor). The fit starts at the highest angle recorded,
  // which is where the hand let go.
  w.write(client.reset_from_rest(), 0);
  tell(say, fmt::format("swing: lift the pendulum to about {:.0f} degrees (either side), hold it still "
                        "for a second and let it go; the cart stays at 0 V",
                        plan.swing_angle * 180.0 / std::numbers::pi));
  const int wait_periods = int(std::lround(plan.release_wait_s / info.dt()));
  int k = 0;
  for (; k < wait_periods; ++k) {
    const auto& o = step(client, plan, 0.0);
    w.write(o, 0);
    if (std::fabs(o.state().theta()) > 0.5 * plan.swing_angle) break;
  }
  if (k == wait_periods)
    throw std::runtime_error(fmt::format("swing: the pendulum was not lifted within {:.0f} s",
                                         plan.release_wait_s));
  tell(say, "swing: lifted; recording until it has swung for the set time");
  // Wait for the release (the angle falls below its largest value), then record.
  double highest = 0.0;
  for (int j = 0; j < wait_periods; ++j) {
    const auto& o = step(client, plan, 0.0);
    w.write(o, 0);
    highest = std::max(highest, std::fabs(o.state().theta()));
    if (std::fabs(o.state().theta()) < 0.5 * highest) break;
  }
  for (int j = 0; j < periods; ++j) w.write(step(client, plan, 0.0), 0);
  return w.finish();
}

std::size_t run_cart_steps(env::LliClient& client, const ExperimentPlan& plan,
                           const std::filesystem::path& out, const Say& say) {
  const v1::Info info = client.hello();
  const double D = step_distance(plan, info);
  Recorder w(client, info, out, "cart_steps", {{"distance", fmt::format("{:.17g}", D)}});
  const int timeout = int(std::lround(plan.phase_timeout_s / info.dt()));
  const int settle = int(std::lround(plan.settle_s / info.dt()));
  int segment = 0;
  for (double U : plan.step_voltages) {
    if (!(U > 0.0)) throw std::invalid_argument(fmt::format("cart steps: voltage {} is not positive", U));
    U = std::min(U, info.max_voltage());
    tell(say, fmt::format("cart steps: {:.2f} V, reversals at +-{:.3f} m{}", U, D,
                          info.arbitrary_reset() ? "" : " (after the rig's reset: the cart re-centred, the pendulum still)"));
    v1::Observation o = client.reset_from_rest();
    w.write(o, segment);
    // Drive at `v` until the cart would pass `target` in the direction of `v` within the
    // look-ahead (the next command acts a period, the delay and tau later); then the next phase.
    const auto drive = [&](double v, double target) {
      for (int k = 0; k < timeout; ++k) {
        const double ahead = o.state().x() + kLookAhead_s * o.state().xdot();
        if ((v > 0 && ahead >= target) || (v < 0 && ahead <= target)) return;
        o = step(client, plan, v);
        w.write(o, segment);
      }
    };
    for (double sign : {1.0, -1.0}) {
      drive(sign * U, sign * D);
      drive(-sign * U, -sign * D);
      drive(sign * U, 0.0);
      for (int k = 0; k < settle; ++k) {
        o = step(client, plan, 0.0);
        w.write(o, segment);
      }
    }
    ++segment;
  }
  return w.finish();
}

std::size_t record_telemetry(env::LliClient& client, const std::filesystem::path& out, double seconds,
                             const std::function<bool()>& stop) {
  const v1::Info info = client.hello();
  if (info.telemetry_endpoint().empty())
    throw std::runtime_error("record: the daemon publishes no telemetry (telemetry.endpoint)");
  env::LliObserver observer(telemetry_endpoint(client, info));
  RecordingWriter w(out, "telemetry", info);
  const auto t0 = std::chrono::steady_clock::now();
  // Each observation is written when the next one arrives, which tells whether it began a
  // segment: a reset done at once (the twin's) is answered with the period it starts in, and the
  // first tick after it repeats that sequence number; a reset that takes periods (the rig's)
  // ends where flags.resetting falls.
  std::optional<v1::Observation> held;
  int segment = 0;
  bool resetting = false;
  bool held_starts = false;
  const auto write_held = [&] {
    if (!held) return;
    if (held_starts && w.rows() > 0) ++segment;
    w.write(*held, segment);
  };
  while (!(stop && stop())) {
    if (seconds > 0.0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() >= seconds)
      break;
    const v1::Observation* o = nullptr;
    try {
      o = observer.next(200);
    } catch (const std::exception&) {
      if (stop && stop()) break;  // Ctrl-C interrupted the wait: the end of the recording
      throw;
    }
    if (!o) continue;
    if (held && o->sequence() == held->sequence()) held_starts = true;
    write_held();
    held_starts = resetting && !o->flags().resetting();
    resetting = o->flags().resetting();
    held = *o;
  }
  write_held();
  return w.rows();
}

}  // namespace pendulum::sysid
