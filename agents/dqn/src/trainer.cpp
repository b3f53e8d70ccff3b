#include "pendulum/dqn/trainer.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "pendulum/base/config.hpp"
#include "pendulum/base/files.hpp"
#include "pendulum/dqn/algorithm.hpp"
#include "pendulum/dqn/checkpoint.hpp"
#include "pendulum/dqn/evaluation.hpp"
#include "pendulum/experiment/run_folder.hpp"
#include "pendulum/experiment/run_log.hpp"
#include "pendulum/nn/kernel.hpp"

namespace pendulum::dqn {
namespace fs = std::filesystem;

namespace {

std::string format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const int t = int(s + 0.5);
  return t >= 60 ? fmt::format("{}m{:02d}s", t / 60, t % 60) : fmt::format("{}s", t);
}

// eval.selection of a configuration as text ("" when it has none), to compare a resume's with the run's.
std::string selection_yaml(const std::string& config_yaml) {
  const YAML::Node root = YAML::Load(config_yaml);
  if (!root.IsMap() || !root["eval"] || !root["eval"].IsMap() || !root["eval"]["selection"]) return "";
  return YAML::Dump(root["eval"]["selection"]);
}

// eval.selection: the network on every selection plant, the configured plant's evaluation
// `nominal` reused as the first (same plant, same noise stream), and the worst of them (a NaN
// score counts as the worst).
struct Selection {
  std::vector<experiment::CaseResult> plants;
  double worst = std::numeric_limits<double>::infinity();
  std::string worst_plant;
};

Selection score_selection(const nn::Mlp& net, const RunConfig& rc, const experiment::EvalResult& nominal) {
  const auto& cases = rc.selection->cases();
  Selection s;
  s.plants.push_back(experiment::case_result(cases.front(), nominal, rc.task.episode_steps));
  const std::vector<experiment::PlantCase> mismatched(cases.begin() + 1, cases.end());
  for (auto& c : evaluate_policy_on_cases({&net}, rc.dqn.input_layout(), mismatched, rc.env, rc.eval))
    s.plants.push_back(std::move(c));
  for (const auto& c : s.plants) {
    const double score = std::isnan(c.result.score) ? -std::numeric_limits<double>::infinity() : c.result.score;
    if (score < s.worst) {
      s.worst = score;
      s.worst_plant = c.plant.name;
    }
  }
  return s;
}

}  // namespace

TrainResult train(const TrainOptions& opt) {
  const RunConfig& rc = opt.config;
  const DqnConfig& c = rc.dqn;
  Dqn dqn(rc);
  dqn.on_target_update = opt.on_target_update;
  TrainingState& state = dqn.state();
  Counters& k = state.counters;

  // ---- The run folder: fresh, or cut back to the state of last.pb.
  std::optional<experiment::RunFolder> folder;
  if (!opt.resume) {
    folder = experiment::RunFolder::start(opt.run_dir, "last.pb");
  } else {
    const fs::path last_pb = opt.run_dir / "last.pb";
    const v1::DqnCheckpoint ck = read_checkpoint(last_pb);
    if (ck.kind() != "last") throw std::runtime_error(last_pb.string() + ": not a resumable (last) checkpoint");
    // The network's input is fixed for a run (two layouts can even have the same size).
    const InputLayout was = input_layout(ck, network_from_proto(ck.network(), last_pb.string()), last_pb.string());
    if (was != c.input_layout())
      throw base::ConfigError(fmt::format(
          "{}: dqn.observation_history / dqn.observe_last_action ({} / {}) differ from the run's ({} / {}): the "
          "network's input is fixed for a run; resume without changing them, or start a new run",
          opt.run_dir.string(), c.observation_history, c.observe_last_action, was.history, was.last_action));
    restore(state, ck, last_pb.string());
    // best.pb is chosen by one criterion over the whole run.
    if (selection_yaml(ck.config_yaml()) != selection_yaml(rc.yaml))
      throw base::ConfigError(opt.run_dir.string() +
                              ": eval.selection differs from the run's (added, removed or changed): best.pb is "
                              "chosen by one criterion for the whole run; resume without changing it, or start a "
                              "new run");
    // All steps done but no summary.json (stopped or killed between the last checkpoint and the
    // summary): the resume below only writes the summary.
    if (dqn.done() && fs::exists(opt.run_dir / "summary.json"))
      throw base::ConfigError(fmt::format(
          "{}: the run is complete ({} of dqn.total_timesteps = {} steps done). To train it further: "
          "pendulum-dqn train --resume {} --set dqn.total_timesteps=N (N > {}); for a new run choose another --run-dir",
          opt.run_dir.string(), k.total_steps, c.total_timesteps, opt.run_dir.string(), k.total_steps));
    if (rc.eval.stop_at_target && k.first_target_step >= 0 && fs::exists(opt.run_dir / "summary.json"))
      throw base::ConfigError(fmt::format(
          "{}: the run stopped at its target score (eval.target_score = {} reached at step {}). To train it "
          "further: pendulum-dqn train --resume {} --set eval.stop_at_target=false",
          opt.run_dir.string(), rc.eval.target_score, k.first_target_step, opt.run_dir.string()));
    folder = experiment::RunFolder::resume(opt.run_dir, opt.run_dir, "last.pb",
                                           {ck.counters().learning_csv_bytes(), ck.counters().inference_csv_bytes()});
  }
  // --set on a resume (e.g. more total_timesteps) is part of the run from here on.
  folder->write_config(rc.yaml + "\n");
  experiment::RunLog log(folder->file("train.log"), opt.echo_log);
  const double clock_start = experiment::monotonic_s(), cpu_start = experiment::process_cpu_s();
  const double wall_offset = k.wall_s, cpu_offset = k.cpu_s;
  auto wall = [&] { return wall_offset + (experiment::monotonic_s() - clock_start); };
  auto cpu = [&] { return cpu_offset + (experiment::process_cpu_s() - cpu_start); };

  EnvironmentSource envs(rc.env);
  const double amplitude = envs.evaluation().plant().amplitude();  // the plant's U, not the config's
  base::write_file_atomically(folder->file("plant.yaml"), env::describe_plant(envs.evaluation()) +
                                                             env::describe_randomization(rc.env.randomize));
  log.start(wall(), {"pendulum-dqn train", opt.run_dir,
                     opt.resume ? fmt::format("step {}", k.total_steps) : std::string(), rc.seed,
                     fmt::format("{} steps", c.total_timesteps), envs.evaluation().description(),
                     fmt::format("batch {}, {} thread(s), target cache {}, NN kernel {}", c.batch_size,
                                 state.learner.config().threads, state.learner.caches_target() ? "on" : "off",
                                 nn::to_string(nn::current_kernel()))});
  if (rc.env.randomize.enabled())
    log.line(wall(), "training plants drawn per episode: " + rc.env.randomize.describe() +
                         " (evaluations on the configured plant)");
  if (rc.selection)
    log.line(wall(), fmt::format("best.pb chosen by the worst score over {} plants (eval.selection)",
                                 rc.selection->cases().size()));

  // ---- Checkpoints: best.pb is the network, last.pb the whole training state.
  auto network_checkpoint = [&](const char* kind, double score) {
    v1::DqnCheckpoint ck;
    ck.set_format_version(kCheckpointFormatVersion);
    ck.set_kind(kind);
    ck.set_config_yaml(rc.yaml);
    fill_observation_layout(ck.mutable_observation(), amplitude, c.input_layout());
    network_to_proto(state.learner.online(), ck.mutable_network());
    ck.set_train_step(k.total_steps);
    ck.set_score(score);
    if (rc.env.randomize.enabled()) ck.set_randomization(rc.env.randomize.describe());
    return ck;
  };
  auto save_last = [&] {
    const experiment::CsvBytes bytes = folder->flush();
    k.wall_s = wall();
    k.cpu_s = cpu();
    v1::DqnCheckpoint ck = network_checkpoint("last", k.last_score);
    serialize(state, &ck);
    ck.mutable_counters()->set_learning_csv_bytes(bytes.learning);
    ck.mutable_counters()->set_inference_csv_bytes(bytes.inference);
    write_checkpoint(folder->file("last.pb"), ck);
  };

  // A fresh run is resumable from its first moment: a stop before the first episode ends (or a
  // kill) leaves a checkpoint at step 0, not a folder that --resume cannot continue.
  if (!opt.resume) save_last();

  // ---- The evaluation protocol (docs/evaluation.md) on the online network.
  bool reached = rc.eval.stop_at_target && k.first_target_step >= 0;  // the run stops at the target
  // With eval.selection, best.pb is the network whose worst plant of the selection is best, and
  // selection/robustness.csv is that network's report on it.
  auto evaluate_now = [&](std::int64_t due_step) {
    const auto r = evaluate_policy({&state.learner.online()}, c.input_layout(), envs.evaluation(), rc.eval);
    ++k.evaluations;
    folder->inference_rows(std::uint64_t(due_step), r);
    k.last_score = r.score;
    std::string selection_note;
    if (rc.selection) {
      const Selection sel = score_selection(state.learner.online(), rc, r);
      selection_note = fmt::format(", worst of {} selection plants {:.4f} ({})", sel.plants.size(), sel.worst,
                                   sel.worst_plant);
      if (sel.worst > k.best_selection_score) {
        k.best_selection_score = sel.worst;
        k.best_score = k.last_score;
        k.best_step = due_step;
        v1::DqnCheckpoint ck = network_checkpoint("best", k.best_score);
        ck.set_selection_score(k.best_selection_score);
        write_checkpoint(folder->file("best.pb"), ck);
        experiment::write_robustness_report(folder->file("selection"), sel.plants,
                                            fmt::format("best.pb (step {}) on eval.selection", due_step));
      }
    } else if (k.last_score > k.best_score) {
      k.best_score = k.last_score;
      k.best_step = due_step;
      write_checkpoint(folder->file("best.pb"), network_checkpoint("best", k.best_score));
    }
    if (k.first_target_step < 0 && k.last_score >= rc.eval.target_score) {
      k.first_target_step = due_step;
      k.first_target_wall_s = wall();
    }
    if (rc.selection)
      log.line(wall(), fmt::format("step {}: score {:.4f}{}; best.pb: step {}, worst {:.4f}", due_step,
                                   k.last_score, selection_note, k.best_step, k.best_selection_score));
    else
      log.line(wall(), fmt::format("step {}: score {:.4f} (best {:.4f} at {})", due_step, k.last_score,
                                   k.best_score, k.best_step));
    reached = rc.eval.stop_at_target && k.first_target_step >= 0;
  };

  // ---- The loop: episodes of act / env.step / dqn.step, evaluations on the protocol's schedule.
  const std::int64_t start_steps = k.total_steps;
  double last_progress = -1.0;
  std::int64_t last_checkpoint = k.total_steps;
  std::int64_t pending_evaluation = -1;  // a daemon is one plant: evaluate at the episode's end
  bool stopped = false;
  ObservationHistory history(c.input_layout());
  std::vector<float> obs_v(std::size_t(history.size())), next_v(obs_v.size());
  float *obs = obs_v.data(), *next_obs = next_v.data();
  while (!dqn.done() && !reached) {
    env::Environment& env = envs.training(k.episodes);
    std::copy_n(history.reset(env.reset()), history.size(), obs);
    double episode_return = 0.0, epsilon = dqn.epsilon();
    int episode_length = 0;
    for (;;) {
      epsilon = dqn.epsilon();
      const int action = dqn.act(obs);
      const sim::Transition tr = env.step(action);
      std::copy_n(history.push(tr.observation, action), history.size(), next_obs);
      dqn.step(obs, action, float(tr.reward), next_obs, tr.terminated, tr.truncated);
      ++episode_length;
      episode_return += tr.reward;
      if (rc.eval.every_steps > 0 && k.total_steps % std::int64_t(rc.eval.every_steps) == 0) {
        if (env.capabilities().copies)
          evaluate_now(k.total_steps);
        else
          pending_evaluation = k.total_steps;
      }
      std::copy_n(next_obs, history.size(), obs);
      if (tr.terminated || tr.truncated || dqn.done() || reached) break;
      // A real-time plant does not wait for the episode's end to stop (and is left at 0 V).
      if (!env.capabilities().lockstep && opt.interrupt && opt.interrupt->load()) {
        env.stop();
        break;
      }
    }
    const double episode_score = episode_return / rc.task.episode_steps;
    folder->learning_row({std::uint64_t(k.episodes), episode_score, double(episode_length),
                          std::uint64_t(k.total_steps), wall(), epsilon});
    // Same network as at the due step when training happens once per episode (the paper's).
    if (pending_evaluation >= 0) {
      evaluate_now(pending_evaluation);
      pending_evaluation = -1;
    }
    dqn.end_episode();

    const double now = wall();
    if (log.terminal() && now - last_progress >= 0.5) {
      last_progress = now;
      const double rate = double(k.total_steps - start_steps) / std::max(1e-9, now - wall_offset);
      log.progress(fmt::format("{:>7}/{} steps  {:6.0f} steps/s  ep {:4}  last {:+.3f}  eval {:.3f}  best {:.3f}  ETA {:>6}",
                               k.total_steps, c.total_timesteps, rate, k.episodes, episode_score, k.last_score,
                               std::isfinite(k.best_score) ? k.best_score : NAN,
                               format_duration(double(c.total_timesteps - k.total_steps) / std::max(rate, 1e-9))));
    }
    // A stop request after the last step is not an interruption: all that is left is the summary.
    const bool finished = dqn.done() || reached;
    const bool interrupted = !finished && ((opt.interrupt && opt.interrupt->load()) ||
                                           (opt.stop_after_steps >= 0 && k.total_steps >= opt.stop_after_steps));
    if (interrupted) {
      save_last();
      log.line(wall(), fmt::format("interrupted at step {} (episode {}); resume with --resume", k.total_steps,
                                   k.episodes));
      stopped = true;
      break;
    }
    if (reached) break;
    if (k.total_steps - last_checkpoint >= c.checkpoint_every_steps) {
      save_last();
      last_checkpoint = k.total_steps;
    }
  }

  TrainResult result;
  result.best_score = k.best_score;
  result.best_step = k.best_step;
  result.total_steps = k.total_steps;
  result.episodes = k.episodes;
  result.wall_s = wall();
  if (stopped) return result;

  save_last();
  // Whether best.pb swings up from rest, which no evaluation of the protocol's default tries.
  if (fs::exists(folder->file("best.pb"))) {
    const v1::DqnCheckpoint best = read_checkpoint(folder->file("best.pb"));
    const nn::Mlp net = network_from_proto(best.network(), folder->file("best.pb").string());
    result.best_rest = check_rest_start({&net}, c.input_layout(), rc.env);
  }
  experiment::Json summary;
  summary.set("agent", std::string("dqn"))
      .set("best_score", k.best_score)
      .set("best_step", k.best_step)
      .set("total_steps", k.total_steps)
      .set("wall_s", result.wall_s)
      .set("cpu_s", cpu())
      .set("episodes", k.episodes)
      .set("gradient_steps", state.learner.gradient_steps())
      .set("evaluations", k.evaluations)
      .set("last_score", k.last_score)
      .set("target_score", rc.eval.target_score)
      .set("first_target_step", k.first_target_step < 0 ? experiment::Json::Value(nullptr) : k.first_target_step)
      .set("first_target_wall_s", k.first_target_wall_s)
      .set("stopped_at_target", reached)
      .set("threads", std::int64_t(state.learner.config().threads))
      .set("seed", rc.seed)
      .set("env", rc.env.endpoint)
      .set("amplitude_V", amplitude);
  if (rc.env.randomize.enabled()) summary.set("randomize", rc.env.randomize.describe());
  if (rc.selection)
    summary.set("selection_plants", std::int64_t(rc.selection->cases().size()))
        .set("best_selection_score", k.best_selection_score);
  if (const auto& rest = result.best_rest)
    summary.set("best_rest_returns", rest->returns).set("best_swings_up_from_rest", rest->swings_up());
  folder->write_summary(summary);
  log.line(wall(), fmt::format("done: {} steps, {} episodes, best {:.4f} at step {}", k.total_steps, k.episodes,
                               k.best_score, k.best_step));
  result.complete = true;
  return result;
}

}  // namespace pendulum::dqn
