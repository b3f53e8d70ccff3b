// pendulum-lli: the low-level-interface daemon. Serves the simulated twin (or the rig) over
// ZeroMQ with the pendulum.v1 protocol; see lli/README.md.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>
#include <sys/mman.h>
#include <sched.h>

#include <atomic>
#include <csignal>
#include <cstdio>

#include "bench.hpp"
#include "pendulum/base/exit_codes.hpp"
#include "pendulum/base/version.hpp"
#include "pendulum/lli/server.hpp"
#include "pendulum/lli/supervisor.hpp"
#include "pendulum/lli/twin.hpp"


namespace {

std::atomic<bool> g_stop{false};

extern "C" void on_signal(int) { g_stop.store(true); }

void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: poll and clock_nanosleep return EINTR and we look at g_stop
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
}

void apply_realtime(const pendulum::lli::RealTimeSettings& rt) {
  if (rt.lock_memory && mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
    spdlog::warn("realtime.lock_memory: mlockall failed ({}); continuing without",
                 std::strerror(errno));
  if (rt.priority > 0) {
    sched_param p{};
    p.sched_priority = rt.priority;
    if (sched_setscheduler(0, SCHED_FIFO, &p) != 0)
      spdlog::warn("realtime.priority {}: SCHED_FIFO refused ({}); running with normal priority",
                   rt.priority, std::strerror(errno));
  }
}

std::unique_ptr<pendulum::lli::Backend> make_backend(const pendulum::lli::Settings& s) {
  using namespace pendulum::lli;
  const BackendContext ctx{s.config_file, s.backend, s.daemon.mode == Mode::real_time};
  if (s.backend == "twin") return make_twin_backend(s.backend_section, ctx);
#if defined(PENDULUM_HAVE_RIG)
  return make_rig_backend(s.backend_section, ctx);
#else
  throw ConfigError(s.config_file +
                    ": key 'backend' is 'rig' but this build has no rig backend (libgpiod was "
                    "not found when it was built)");
#endif
}

int serve(const std::string& config_file, const std::vector<std::string>& overrides,
          const std::vector<std::string>& origins, const std::string& ready_file) {
  using namespace pendulum::lli;
  Settings settings = read_settings(load_config_file(config_file, overrides, origins), config_file);
  settings.server.ready_file = ready_file;
  settings.daemon.build_version = pendulum::base::build_version();
  spdlog::set_level(spdlog::level::from_str(settings.log_level));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ pendulum-lli: %v");

  install_signal_handlers();
  // READY=1, STATUS= and WATCHDOG=1 come from the loop itself (Daemon::set_supervisor): READY
  // once the backend has homed, the watchdog only while ticks or requests progress. Declared
  // before the daemon, which notifies STOPPING=1 when it shuts down.
  SystemdNotifier notifier;
  Daemon daemon(settings.daemon, make_backend(settings));
  apply_realtime(settings.realtime);
  zmq::context_t context(1);
  if (settings.realtime.priority > 1) {
    // libzmq's I/O thread carries every request to the loop, so it must come before other
    // processes (or a connection storm delays the controller's steps), but after the loop: at
    // the loop's own priority it could hold the loop's core through a burst of handshakes.
    context.set(zmq::ctxopt::thread_sched_policy, SCHED_FIFO);
    context.set(zmq::ctxopt::thread_priority, settings.realtime.priority - 1);
  }
  pendulum::base::MonotonicClock clock;
  Server server(settings.server, daemon, clock, context);
  const BackendInfo& info = daemon.backend().info();
  spdlog::info("pendulum-lli {} (protocol pendulum.v1), config {}", pendulum::base::build_version(), config_file);
  spdlog::info("backend {}: {}", info.kind, info.description);
  spdlog::info("mode {}, dt {} s, U {} V, max {} V, soft limit {} m, watchdog {} ticks, lease "
               "timeout {} ms",
               to_string(settings.daemon.mode), info.dt, info.amplitude, info.max_voltage,
               settings.daemon.soft_limit, settings.daemon.watchdog_ticks,
               settings.daemon.lease_timeout_ns / 1'000'000);
  spdlog::info("control {} (ROUTER), telemetry {} (PUB)", server.control_endpoint(),
               server.telemetry_endpoint());
  if (notifier.enabled())
    spdlog::info("systemd: notifications on, watchdog {}",
                 notifier.watchdog_ns() > 0
                     ? std::to_string(notifier.watchdog_ns() / 1'000'000) + " ms"
                     : std::string("off"));
  daemon.set_supervisor(&notifier);
  server.run(g_stop);
  daemon.shutdown();
  spdlog::info("stopped; motor at 0 V");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"pendulum-lli: the cart-pendulum's low-level-interface daemon (twin or rig), "
               "protocol pendulum.v1 over ZeroMQ"};
  app.set_version_flag("--version", std::string("pendulum-lli ") + pendulum::base::build_version());
  std::string config_file;
  std::vector<std::string> overrides;
  std::string mode, control, telemetry, backend, log_level, ready_file;
  app.add_option("--config", config_file,
                 "YAML settings, e.g. config/lli-sim.yaml (REQUIRED to serve; not for bench and keygen)");
  app.add_option("--set", overrides, "override a setting KEY=VALUE (repeatable), e.g. --set lease.timeout_ms=10000");
  app.add_option("--mode", mode, "lockstep | real_time (= --set mode=...; default: the file's, else lockstep)");
  app.add_option("--backend", backend, "twin | rig (= --set backend=...; default: the file's, else twin)");
  app.add_option("--control", control,
                 "control endpoint tcp://ADDRESS:PORT (port * = any free one), ipc://PATH (= --set "
                 "control.endpoint=...; default: the file's, else tcp://127.0.0.1:10010)");
  app.add_option("--telemetry", telemetry,
                 "telemetry endpoint, same forms (= --set telemetry.endpoint=...; default: the file's, else "
                 "tcp://127.0.0.1:10011)");
  app.add_option("--log-level", log_level,
                 "trace | debug | info | warn | error (= --set log.level=...; default: the file's, else info)");
  app.add_option("--ready-file", ready_file,
                 "once bound, write the actual endpoints here, useful with port '*' (default: none)");
  app.footer("Exit codes: 0 ok (also after SIGTERM/SIGINT: the daemon's normal stop), 1 runtime failure, 2 usage "
             "or configuration error.\n"
             "Example: pendulum-lli --config config/lli-sim.yaml --control tcp://127.0.0.1:10010");
  pendulum::lli::BenchOptions bench;
  CLI::App* bench_cmd = app.add_subcommand(
      "bench", "lockstep round trips over tcp loopback and ipc:// (median, p99, steps/s)");
  bench_cmd->add_option("--steps", bench.steps, "round trips per transport")
      ->check(CLI::PositiveNumber)->capture_default_str();
  bench_cmd->add_option("--endpoint", bench.endpoint,
                        "measure a running daemon at this endpoint (default: in-process daemons)");
  bench_cmd->footer("Example: pendulum-lli bench --steps 20000");
  std::string key_prefix;
  bool force = false;
  CLI::App* keygen_cmd = app.add_subcommand(
      "keygen", "make a CURVE key pair: PREFIX.key (secret, mode 0600) and PREFIX.pub (give this "
                "one to the other side; append a client's to controller_keys or observer_keys)");
  keygen_cmd->add_option("prefix", key_prefix,
                         "e.g. keys/server or keys/alice (relative to the working directory; missing folders "
                         "are created)")->required();
  keygen_cmd->add_flag("--force", force, "overwrite existing key files");
  keygen_cmd->footer("Example: pendulum-lli keygen keys/server");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return pendulum::base::exit_for_parse_error(app, e, argc, argv);
  }
  // Where each override came from, so that a bad value blames the option, not the file.
  std::vector<std::string> origins;
  for (const auto& o : overrides) origins.push_back("--set " + o);
  try {
    if (*bench_cmd) return pendulum::lli::run_bench(bench);
    if (*keygen_cmd) {
      const auto keys = pendulum::lli::generate_curve_key_pair();
      pendulum::lli::write_key_pair(key_prefix, keys, force);
      std::printf("%s.key (secret) and %s.pub written; public key %s\n", key_prefix.c_str(),
                  key_prefix.c_str(), keys.public_key.c_str());
      return 0;
    }
    if (config_file.empty()) {
      std::fprintf(stderr, "pendulum-lli: --config FILE is required (see --help)\n");
      return pendulum::base::kExitUsage;
    }
    const auto option = [&](const std::string& name, const std::string& value, const std::string& key) {
      if (value.empty()) return;
      overrides.push_back(key + "=\"" + value + "\"");
      origins.push_back(name + " " + value);
    };
    option("--mode", mode, "mode");
    option("--backend", backend, "backend");
    option("--control", control, "control.endpoint");
    option("--telemetry", telemetry, "telemetry.endpoint");
    option("--log-level", log_level, "log.level");
    return serve(config_file, overrides, origins, ready_file);
  } catch (const pendulum::lli::ConfigError& e) {
    std::fprintf(stderr, "pendulum-lli: %s\n", e.what());
    return pendulum::base::kExitUsage;
  } catch (const std::exception& e) {
    // The Daemon's destructor has already put the motor at 0 V by the time we get here.
    std::fprintf(stderr, "pendulum-lli: %s\n", e.what());
    return pendulum::base::kExitFailure;
  }
}
