#include "pendulum/dqn/trainer.hpp"

#include <fmt/format.h>
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "pendulum/agents/config.hpp"
#include "pendulum/dqn/checkpoint.hpp"
#include "pendulum/dqn/evaluation.hpp"
#include "pendulum/dqn/learner.hpp"
#include "pendulum/dqn/replay_buffer.hpp"

namespace pendulum::dqn {
namespace fs = std::filesystem;

namespace {

// Seed roles: every random stream of a run derives from (seed, role) and nothing else.
enum : std::uint64_t { kInitRole = 11, kExploreRole = 12, kSampleRole = 13 };

struct Counters {
  std::int64_t total_steps = 0;
  std::int64_t episodes = 0;
  std::int64_t steps_since_training = 0;
  std::int64_t evaluations = 0;
  double wall_s = 0.0;
  double cpu_s = 0.0;
  double best_score = -std::numeric_limits<double>::infinity();
  std::int64_t best_step = -1;
  double last_score = std::numeric_limits<double>::quiet_NaN();
  std::int64_t first_target_step = -1;
  double first_target_wall_s = std::numeric_limits<double>::quiet_NaN();
};

std::string rng_text(const std::mt19937_64& rng) {
  std::ostringstream os;
  os << rng;
  return os.str();
}

void rng_restore(std::mt19937_64& rng, const std::string& text, const std::string& source) {
  std::istringstream is(text);
  is >> rng;
  if (!is) throw std::runtime_error(source + ": corrupt random-generator state");
}

template <class Field, class Vec>
void copy_field(const Field& f, Vec& v, const std::string& what, const std::string& source) {
  if (std::int64_t(f.size()) != std::int64_t(v.size()))
    throw std::runtime_error(source + ": " + what + " has " + std::to_string(f.size()) +
                             " values, expected " + std::to_string(v.size()) +
                             " (was the configuration changed?)");
  std::copy(f.begin(), f.end(), v.begin());
}

std::string json_number(double v) {
  return std::isfinite(v) ? fmt::format("{:.10g}", v) : std::string("null");
}

std::string format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const int t = int(s + 0.5);
  return t >= 60 ? fmt::format("{}m{:02d}s", t / 60, t % 60) : fmt::format("{}s", t);
}

class Log {
 public:
  explicit Log(const fs::path& file) : out_(file, std::ios::app) {
    if (!out_) throw std::runtime_error(file.string() + ": cannot open the log");
  }
  template <class... A>
  void operator()(double wall_s, fmt::format_string<A...> f, A&&... a) {
    out_ << fmt::format("[{:9.2f} s] ", wall_s) << fmt::format(f, std::forward<A>(a)...) << '\n';
    out_.flush();
  }

 private:
  std::ofstream out_;
};

}  // namespace

TrainResult train(const TrainOptions& opt) {
  const RunConfig& rc = opt.config;
  const DqnConfig& c = rc.dqn;
  const fs::path dir = opt.run_dir;
  const fs::path last_pb = dir / "last.pb", best_pb = dir / "best.pb";
  const fs::path learning_csv = dir / "learning.csv", inference_csv = dir / "inference.csv";
  const int obs_size = sim::kObservationSize;
  const double episode_steps = rc.task.episode_steps;

  // ---- The agent: networks + Adam, replay buffer, random streams.
  LearnerConfig lc;
  lc.sizes = {obs_size};
  lc.sizes.insert(lc.sizes.end(), c.net_arch.begin(), c.net_arch.end());
  lc.sizes.push_back(sim::kActionCount);
  lc.init = c.init;
  lc.adam.learning_rate = float(c.learning_rate);
  lc.gamma = float(c.gamma);
  lc.max_grad_norm = float(c.max_grad_norm);
  lc.double_dqn = c.double_dqn;
  lc.batch_size = c.batch_size;
  lc.threads = c.resolved_threads();
  lc.target_cache = c.target_cache && c.tau >= 1.0;
  lc.replay_capacity = c.buffer_size;
  Learner learner(lc, derive_seed(rc.seed, kInitRole, 0));
  ReplayBuffer buffer(c.buffer_size, obs_size);
  std::mt19937_64 explore_rng(derive_seed(rc.seed, kExploreRole, 0));
  std::mt19937_64 sample_rng(derive_seed(rc.seed, kSampleRole, 0));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<int> random_action(0, sim::kActionCount - 1);
  Counters k;

  // ---- The run folder: fresh, or cut back to the state of last.pb.
  if (!opt.resume) {
    if (fs::exists(dir / "summary.json") || fs::exists(last_pb))
      throw std::runtime_error(dir.string() + ": already holds a run (use --resume, or another folder)");
    fs::create_directories(dir);
    agents::write_file_atomically(dir / "config.yaml", rc.yaml + "\n");
    agents::write_file_atomically(learning_csv, "episode,return,length,cumulative_steps,wall_s,epsilon\n");
    agents::write_file_atomically(inference_csv, "train_step,episode_index,theta0,return,length\n");
  } else {
    const v1::DqnCheckpoint ck = read_checkpoint(last_pb);
    const std::string src = last_pb.string();
    if (ck.kind() != "last") throw std::runtime_error(src + ": not a resumable (last) checkpoint");
    const nn::Mlp online = network_from_proto(ck.network(), src);
    if (!online.same_shape(learner.online()))
      throw std::runtime_error(src + ": network shape differs from the configuration's net_arch");
    learner.online().flat() = online.flat();
    learner.target().flat() = network_from_proto(ck.target_network(), src).flat();
    auto& adam = learner.optimizer();
    adam.steps = ck.optimizer().steps();
    copy_field(ck.optimizer().first_moment(), adam.m, "optimizer.first_moment", src);
    copy_field(ck.optimizer().second_moment(), adam.v, "optimizer.second_moment", src);
    const auto& rb = ck.replay();
    if (rb.capacity() != buffer.capacity() || rb.observation_size() != obs_size)
      throw std::runtime_error(src + ": replay buffer shape differs from the configuration");
    copy_field(rb.observations(), buffer.observations(), "replay.observations", src);
    copy_field(rb.next_observations(), buffer.next_observations(), "replay.next_observations", src);
    copy_field(rb.actions(), buffer.actions(), "replay.actions", src);
    copy_field(rb.rewards(), buffer.rewards(), "replay.rewards", src);
    copy_field(rb.dones(), buffer.dones(), "replay.dones", src);
    copy_field(rb.serials(), buffer.serials(), "replay.serials", src);
    buffer.restore_counters(rb.position(), rb.full(), rb.added());
    if (learner.caches_target()) {
      auto& tc = learner.target_cache();
      tc.target_version = ck.target_cache().target_version();
      copy_field(ck.target_cache().q(), tc.q, "target_cache.q", src);
      copy_field(ck.target_cache().serials(), tc.serial, "target_cache.serials", src);
      copy_field(ck.target_cache().versions(), tc.version, "target_cache.versions", src);
    }
    for (const auto& r : ck.rngs()) {
      if (r.role() == "explore") rng_restore(explore_rng, r.state(), src);
      else if (r.role() == "sample") rng_restore(sample_rng, r.state(), src);
    }
    const auto& n = ck.counters();
    k.total_steps = n.total_steps();
    k.episodes = n.episodes();
    k.steps_since_training = n.steps_since_training();
    k.evaluations = n.evaluations();
    k.wall_s = n.wall_s();
    k.cpu_s = n.cpu_s();
    k.best_score = n.best_score();
    k.best_step = n.best_step();
    k.last_score = n.last_score();
    k.first_target_step = n.first_target_step();
    k.first_target_wall_s = n.first_target_wall_s();
    if (k.total_steps >= c.total_timesteps)
      throw std::runtime_error(dir.string() + ": the run already has its " +
                               std::to_string(c.total_timesteps) + " steps");
    fs::resize_file(learning_csv, n.learning_csv_bytes());
    fs::resize_file(inference_csv, n.inference_csv_bytes());
    fs::remove(dir / "summary.json");
    // --set on a resume (e.g. more total_timesteps) is part of the run from here on.
    agents::write_file_atomically(dir / "config.yaml", rc.yaml + "\n");
  }
  std::ofstream learning(learning_csv, std::ios::app), inference(inference_csv, std::ios::app);
  if (!learning || !inference) throw std::runtime_error(dir.string() + ": cannot append to the CSV files");
  Log log(dir / "train.log");

  const auto clock_start = std::chrono::steady_clock::now();
  const double wall_offset = k.wall_s;
  // CPU time of this process, so that runs on a shared machine can be compared.
  auto cpu = [&] {
    rusage u{};
    ::getrusage(RUSAGE_SELF, &u);
    return k.cpu_s + double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
           1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
  };
  auto wall = [&] {
    return wall_offset + std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start).count();
  };
  log(wall(), "{} (seed {}, {} steps, batch {}, {} thread(s), target cache {}, env {})",
      opt.resume ? "resuming at step " + std::to_string(k.total_steps) : std::string("training"), rc.seed,
      c.total_timesteps, c.batch_size, lc.threads, lc.target_cache ? "on" : "off", rc.env.endpoint);

  // ---- Checkpoints.
  auto network_checkpoint = [&](const char* kind) {
    v1::DqnCheckpoint ck;
    ck.set_format_version(kCheckpointFormatVersion);
    ck.set_kind(kind);
    ck.set_config_yaml(rc.yaml);
    fill_observation_layout(ck.mutable_observation(), rc.model.U);
    network_to_proto(learner.online(), ck.mutable_network());
    ck.set_train_step(k.total_steps);
    return ck;
  };
  auto save_last = [&] {
    learning.flush();
    inference.flush();
    v1::DqnCheckpoint ck = network_checkpoint("last");
    ck.set_score(k.last_score);
    network_to_proto(learner.target(), ck.mutable_target_network());
    auto* o = ck.mutable_optimizer();
    const auto& adam = learner.optimizer();
    o->set_steps(adam.steps);
    o->set_learning_rate(adam.config().learning_rate);
    o->set_beta1(adam.config().beta1);
    o->set_beta2(adam.config().beta2);
    o->set_eps(adam.config().eps);
    o->mutable_first_moment()->Assign(adam.m.data(), adam.m.data() + adam.m.size());
    o->mutable_second_moment()->Assign(adam.v.data(), adam.v.data() + adam.v.size());
    auto* rb = ck.mutable_replay();
    rb->set_capacity(buffer.capacity());
    rb->set_observation_size(obs_size);
    rb->set_position(buffer.position());
    rb->set_full(buffer.full());
    rb->set_added(buffer.added());
    rb->mutable_observations()->Assign(buffer.observations().begin(), buffer.observations().end());
    rb->mutable_next_observations()->Assign(buffer.next_observations().begin(), buffer.next_observations().end());
    rb->set_actions(std::string(buffer.actions().begin(), buffer.actions().end()));
    rb->mutable_rewards()->Assign(buffer.rewards().begin(), buffer.rewards().end());
    rb->set_dones(std::string(buffer.dones().begin(), buffer.dones().end()));
    rb->mutable_serials()->Assign(buffer.serials().begin(), buffer.serials().end());
    if (learner.caches_target()) {
      auto& tc = learner.target_cache();
      auto* t = ck.mutable_target_cache();
      t->set_target_version(tc.target_version);
      t->mutable_q()->Assign(tc.q.begin(), tc.q.end());
      t->mutable_serials()->Assign(tc.serial.begin(), tc.serial.end());
      t->mutable_versions()->Assign(tc.version.begin(), tc.version.end());
    }
    auto* r1 = ck.add_rngs();
    r1->set_role("explore");
    r1->set_state(rng_text(explore_rng));
    auto* r2 = ck.add_rngs();
    r2->set_role("sample");
    r2->set_state(rng_text(sample_rng));
    auto* n = ck.mutable_counters();
    n->set_total_steps(k.total_steps);
    n->set_episodes(k.episodes);
    n->set_gradient_steps(learner.gradient_steps());
    n->set_steps_since_training(k.steps_since_training);
    n->set_wall_s(wall());
    n->set_cpu_s(cpu());
    n->set_best_score(k.best_score);
    n->set_best_step(k.best_step);
    n->set_first_target_step(k.first_target_step);
    n->set_first_target_wall_s(k.first_target_wall_s);
    n->set_learning_csv_bytes(fs::file_size(learning_csv));
    n->set_inference_csv_bytes(fs::file_size(inference_csv));
    n->set_last_score(k.last_score);
    n->set_evaluations(k.evaluations);
    write_checkpoint(last_pb, ck);
  };

  // ---- The evaluation protocol (paper.md §3) on the online network.
  bool reached = false;  // eval.stop_at_target and the target score was reached
  EnvironmentSource envs(rc.env);
  const std::vector<double> theta0 = rc.eval.theta0_rad();
  auto evaluate_now = [&](std::int64_t due_step) {
    const auto results = evaluate_policy(learner.online(), envs.evaluation(), theta0);
    ++k.evaluations;
    for (size_t e = 0; e < results.size(); ++e)
      inference << fmt::format("{},{},{:.9g},{:.9g},{}\n", due_step, e, results[e].theta0,
                               results[e].normalised_return, results[e].length);
    k.last_score = mean_score(results);
    if (k.last_score > k.best_score) {
      k.best_score = k.last_score;
      k.best_step = due_step;
      v1::DqnCheckpoint ck = network_checkpoint("best");
      ck.set_score(k.best_score);
      write_checkpoint(best_pb, ck);
    }
    if (k.first_target_step < 0 && k.last_score >= rc.eval.target_score) {
      k.first_target_step = due_step;
      k.first_target_wall_s = wall();
    }
    log(wall(), "step {}: score {:.4f} (best {:.4f} at {})", due_step, k.last_score, k.best_score,
        k.best_step);
    reached = rc.eval.stop_at_target && k.first_target_step >= 0;
  };

  // ---- Gradient steps: uniform batches from the buffer.
  std::vector<std::int32_t> indices(c.batch_size);
  auto train_for = [&](std::int64_t gradient_steps) {
    for (std::int64_t g = 0; g < gradient_steps; ++g) {
      buffer.sample(sample_rng, indices.data(), c.batch_size);
      learner.update(buffer, indices.data());
    }
    k.steps_since_training = 0;
  };
  auto gradient_steps_now = [&] {
    return c.gradient_steps > 0 ? std::int64_t(c.gradient_steps) : k.steps_since_training;
  };

  // ---- Progress line (terminal only).
  double last_progress = -1.0, last_episode_score = std::numeric_limits<double>::quiet_NaN();
  const std::int64_t start_steps = k.total_steps;
  auto progress = [&](bool final_line) {
    if (!opt.progress) return;
    const double now = wall();
    if (!final_line && now - last_progress < 0.5) return;
    last_progress = now;
    const double rate = (k.total_steps - start_steps) / std::max(1e-9, now - wall_offset);
    fmt::print(stderr, "\r{:>7}/{} steps  {:6.0f} steps/s  ep {:4}  last {:+.3f}  eval {:.3f}  best {:.3f}  ETA {:>6}  ",
               k.total_steps, c.total_timesteps, rate, k.episodes, last_episode_score,
               k.last_score, std::isfinite(k.best_score) ? k.best_score : NAN,
               format_duration((c.total_timesteps - k.total_steps) / std::max(rate, 1e-9)));
    if (final_line) fmt::print(stderr, "\n");
  };

  // ---- The DQN loop (SB3 1.2 DQN.learn as the paper ran it; paper.md §4).
  float obs[sim::kObservationSize], next_obs[sim::kObservationSize];
  std::int64_t last_checkpoint = k.total_steps;
  bool stopped = false;
  std::int64_t pending_evaluation = -1;  // a daemon is one plant: evaluate at the episode's end
  while (k.total_steps < c.total_timesteps) {
    sim::Environment& env = envs.training(k.episodes);
    to_float(env.reset(), obs);
    double episode_return = 0.0;
    int episode_length = 0;
    double epsilon = c.epsilon(k.total_steps);
    for (;;) {
      // ε-greedy (random actions only before learning_starts).
      epsilon = c.epsilon(k.total_steps);
      int action;
      if (k.total_steps < c.learning_starts || unit(explore_rng) < epsilon)
        action = random_action(explore_rng);
      else
        action = learner.greedy_action(obs);

      const sim::Transition tr = env.step(action);
      to_float(tr.observation, next_obs);
      const bool done = tr.terminated || (c.time_limit_as_terminal && tr.truncated);
      buffer.add(obs, action, float(tr.reward), next_obs, done);
      ++k.total_steps;
      ++k.steps_since_training;
      ++episode_length;
      episode_return += tr.reward;

      if (k.total_steps % c.target_update_interval == 0) {
        learner.update_target(c.tau);
        if (opt.on_target_update) opt.on_target_update(k.total_steps, learner.online().flat(), learner.target().flat());
      }
      if (c.train_freq_unit == TrainFrequencyUnit::step && k.total_steps % c.train_freq == 0 &&
          k.total_steps > c.learning_starts)
        train_for(gradient_steps_now());
      if (rc.eval.every_steps > 0 && k.total_steps % rc.eval.every_steps == 0) {
        if (envs.local())
          evaluate_now(k.total_steps);
        else
          pending_evaluation = k.total_steps;
      }
      std::copy(next_obs, next_obs + obs_size, obs);
      if (tr.terminated || tr.truncated || k.total_steps >= c.total_timesteps || reached) break;
      // A daemon may run in real time: do not wait for the episode's end to stop, and leave the
      // motor at 0 V (not stored: it is not part of the episode).
      if (!envs.local() && opt.interrupt && opt.interrupt->load()) {
        try {
          env.step(1);
        } catch (const std::exception&) {
        }
        break;
      }
    }
    ++k.episodes;
    last_episode_score = episode_return / episode_steps;
    learning << fmt::format("{},{:.9g},{},{},{:.3f},{:.6g}\n", k.episodes - 1, last_episode_score,
                            episode_length, k.total_steps, wall(), epsilon);
    // Same network as at the due step when training happens once per episode (the paper's).
    if (pending_evaluation >= 0) {
      evaluate_now(pending_evaluation);
      pending_evaluation = -1;
    }
    if (c.train_freq_unit == TrainFrequencyUnit::episode && k.episodes % c.train_freq == 0 &&
        k.total_steps > c.learning_starts)
      train_for(gradient_steps_now());
    progress(false);

    const bool interrupted = (opt.interrupt && opt.interrupt->load()) ||
                             (opt.stop_after_steps >= 0 && k.total_steps >= opt.stop_after_steps &&
                              k.total_steps < c.total_timesteps);
    if (interrupted) {
      save_last();
      log(wall(), "interrupted at step {} (episode {}); resume with --resume", k.total_steps, k.episodes);
      stopped = true;
      break;
    }
    if (reached) break;
    if (k.total_steps - last_checkpoint >= c.checkpoint_every_steps) {
      save_last();
      last_checkpoint = k.total_steps;
    }
  }
  progress(true);

  TrainResult result;
  result.best_score = k.best_score;
  result.best_step = k.best_step;
  result.total_steps = k.total_steps;
  result.episodes = k.episodes;
  result.wall_s = wall();
  if (stopped) return result;

  save_last();
  const std::string summary = fmt::format(
      "{{\"best_score\": {}, \"best_step\": {}, \"total_steps\": {}, \"wall_s\": {:.3f}, \"cpu_s\": {:.3f}, \"episodes\": {}, "
      "\"gradient_steps\": {}, \"evaluations\": {}, \"last_score\": {}, \"target_score\": {}, "
      "\"first_target_step\": {}, \"first_target_wall_s\": {}, \"stopped_at_target\": {}, "
      "\"threads\": {}, \"seed\": {}, \"env\": \"{}\"}}\n",
      json_number(k.best_score), k.best_step, k.total_steps, result.wall_s, cpu(), k.episodes,
      learner.gradient_steps(), k.evaluations, json_number(k.last_score), json_number(rc.eval.target_score),
      k.first_target_step < 0 ? "null" : std::to_string(k.first_target_step),
      json_number(k.first_target_wall_s), reached ? "true" : "false", lc.threads, rc.seed, rc.env.endpoint);
  agents::write_file_atomically(dir / "summary.json", summary);
  log(wall(), "done: {} steps, {} episodes, best {:.4f} at step {}", k.total_steps, k.episodes, k.best_score,
      k.best_step);
  result.complete = true;
  return result;
}

}  // namespace pendulum::dqn
