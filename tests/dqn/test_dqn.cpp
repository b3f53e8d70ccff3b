// The DQN algorithm: replay ring, a tiny problem learned exactly, checkpoints, the target-update
// schedule, resume = uninterrupted, and configuration errors.
#include <atomic>
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "pendulum/base/config.hpp"
#include "pendulum/dqn/checkpoint.hpp"
#include "pendulum/dqn/config.hpp"
#include "pendulum/dqn/evaluation.hpp"
#include "pendulum/dqn/learner.hpp"
#include "pendulum/dqn/replay_buffer.hpp"
#include "pendulum/dqn/trainer.hpp"

using namespace pendulum;
namespace fs = std::filesystem;

namespace {

const fs::path kData = PENDULUM_DQN_TEST_DATA;

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("pendulum-dqn-test-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

dqn::RunConfig tiny(const std::vector<std::string>& overrides = {}) {
  return dqn::read_run_config(base::load_config(kData / "tiny.yaml", overrides), "tiny.yaml");
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// learning.csv without its wall_s column (the only field that may differ between runs).
std::vector<std::string> learning_rows(const fs::path& p) {
  std::vector<std::string> rows;
  std::ifstream in(p);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cols;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cols.push_back(c);
    if (cols.size() == 6) cols.erase(cols.begin() + 4);
    std::string joined;
    for (const auto& c : cols) joined += c + ",";
    rows.push_back(joined);
  }
  return rows;
}

// Trains tiny(overrides) whole into `whole_dir`, and into `split_dir` stopped after 1300 steps and
// resumed from its checkpoint.
void train_whole_and_split(const std::vector<std::string>& overrides, const fs::path& whole_dir,
                           const fs::path& split_dir) {
  dqn::TrainOptions whole;
  whole.config = tiny(overrides);
  whole.run_dir = whole_dir;
  REQUIRE(dqn::train(whole).complete);

  dqn::TrainOptions first = whole;
  first.run_dir = split_dir;
  first.stop_after_steps = 1300;
  REQUIRE_FALSE(dqn::train(first).complete);
  CHECK_FALSE(fs::exists(split_dir / "summary.json"));
  dqn::TrainOptions rest;
  rest.config = tiny(overrides);
  rest.run_dir = split_dir;
  rest.resume = true;
  REQUIRE(dqn::train(rest).complete);
}

// The two run folders trained the same: networks, optimiser, replay, learning and inference curves.
void check_same_training(const fs::path& a, const fs::path& b) {
  INFO(a.string() << " vs " << b.string());
  const auto ca = dqn::read_checkpoint(a / "last.pb"), cb = dqn::read_checkpoint(b / "last.pb");
  CHECK(ca.network().SerializeAsString() == cb.network().SerializeAsString());
  CHECK(ca.target_network().SerializeAsString() == cb.target_network().SerializeAsString());
  CHECK(ca.optimizer().SerializeAsString() == cb.optimizer().SerializeAsString());
  CHECK(ca.replay().SerializeAsString() == cb.replay().SerializeAsString());
  CHECK(read_text(a / "inference.csv") == read_text(b / "inference.csv"));
  CHECK(learning_rows(a / "learning.csv") == learning_rows(b / "learning.csv"));
}

}  // namespace

TEST_CASE("dqn: the replay buffer wraps around and keeps the newest transitions") {
  dqn::ReplayBuffer b(3, 2);
  for (int i = 0; i < 5; ++i) {
    const float o[2] = {float(i), 0.0f}, o2[2] = {float(i) + 0.5f, 1.0f};
    b.add(o, i % 3, float(10 * i), o2, i == 4);
  }
  CHECK(b.size() == 3);
  CHECK(b.full());
  CHECK(b.position() == 2);
  // Slots 0, 1 hold transitions 3, 4; slot 2 still holds transition 2.
  CHECK(b.observation(0)[0] == 3.0f);
  CHECK(b.observation(1)[0] == 4.0f);
  CHECK(b.observation(2)[0] == 2.0f);
  CHECK(b.next_observation(1)[0] == 4.5f);
  CHECK(b.reward(0) == 30.0f);
  CHECK(b.action(1) == 1);
  CHECK(b.done(1));
  CHECK_FALSE(b.done(0));
  CHECK(b.serial(0) == 4);
  CHECK(b.serial(2) == 3);
  std::mt19937_64 rng(1);
  std::vector<std::int32_t> idx(300);
  b.sample(rng, idx.data(), 300);
  int seen[3] = {0, 0, 0};
  for (int i : idx) {
    REQUIRE(i >= 0);
    REQUIRE(i < 3);
    ++seen[i];
  }
  CHECK(seen[0] > 50);
  CHECK(seen[1] > 50);
  CHECK(seen[2] > 50);
}

TEST_CASE("dqn: DQN learns the optimal Q of a two-state chain") {
  // s0 --a0--> end, r = 0.5;  s0 --a1--> s1, r = 0;  s1 --a1--> end, r = 1;  s1 --a0--> end, r = 0.
  // γ = 0.9: Q*(s0) = (0.5, 0.9), Q*(s1) = (0, 1).
  for (const bool cache : {false, true})
    for (const int threads : {1, 2}) {
      dqn::ReplayBuffer b(4, 2);
      const float s0[2] = {1, 0}, s1[2] = {0, 1};
      b.add(s0, 0, 0.5f, s0, true);
      b.add(s0, 1, 0.0f, s1, false);
      b.add(s1, 1, 1.0f, s1, true);
      b.add(s1, 0, 0.0f, s1, true);
      dqn::LearnerConfig lc;
      lc.sizes = {2, 16, 2};
      lc.gamma = 0.9f;
      lc.batch_size = 16;
      lc.threads = threads;
      lc.target_cache = cache;
      lc.replay_capacity = 4;
      lc.adam.learning_rate = 3e-3f;
      dqn::Learner learner(lc, 1);
      std::mt19937_64 rng(2);
      std::vector<std::int32_t> idx(16);
      for (int step = 1; step <= 3000; ++step) {
        b.sample(rng, idx.data(), 16);
        learner.update(b, idx.data());
        if (step % 100 == 0) learner.update_target(1.0);
      }
      float q0[2], q1[2];
      learner.q_values(s0, q0);
      learner.q_values(s1, q1);
      INFO("cache " << cache << ", threads " << threads);
      CHECK(q0[0] == Approx(0.5).margin(0.03));
      CHECK(q0[1] == Approx(0.9).margin(0.03));
      CHECK(q1[0] == Approx(0.0).margin(0.03));
      CHECK(q1[1] == Approx(1.0).margin(0.03));
      CHECK(learner.greedy_action(s0) == 1);
      CHECK(learner.greedy_action(s1) == 1);
    }
}

TEST_CASE("dqn: the target cache gives the same updates as recomputing the target network") {
  dqn::ReplayBuffer b(500, 5);
  std::mt19937_64 fill(4);
  std::normal_distribution<float> n(0.0f, 1.0f);
  for (int i = 0; i < 500; ++i) {
    float o[5], o2[5];
    for (int j = 0; j < 5; ++j) o[j] = n(fill), o2[j] = n(fill);
    b.add(o, i % 3, n(fill), o2, i % 7 == 0);
  }
  dqn::LearnerConfig lc;
  lc.sizes = {5, 32, 32, 3};
  lc.batch_size = 64;
  lc.replay_capacity = 500;
  dqn::LearnerConfig lc_cache = lc;
  lc_cache.target_cache = true;
  dqn::Learner plain(lc, 9), cached(lc_cache, 9);
  std::mt19937_64 rng(5);
  std::vector<std::int32_t> idx(64);
  for (int s = 1; s <= 60; ++s) {
    b.sample(rng, idx.data(), 64);
    plain.update(b, idx.data());
    cached.update(b, idx.data());
    if (s % 20 == 0) {
      plain.update_target(1.0);
      cached.update_target(1.0);
    }
  }
  CHECK(plain.online().flat().isApprox(cached.online().flat(), 1e-5f));
}

TEST_CASE("dqn: a network survives save and load bit for bit") {
  std::mt19937_64 rng(11);
  nn::Mlp net({5, 256, 256, 3});
  nn::initialise(net, nn::Init::pytorch, rng);
  v1::DqnCheckpoint ck;
  ck.set_format_version(dqn::kCheckpointFormatVersion);
  ck.set_kind("best");
  dqn::network_to_proto(net, ck.mutable_network());
  const fs::path dir = fresh_dir("save");
  fs::create_directories(dir);
  dqn::write_checkpoint(dir / "n.pb", ck);
  const nn::Mlp back = dqn::network_from_proto(dqn::read_checkpoint(dir / "n.pb").network(), "n.pb");
  REQUIRE(back.same_shape(net));
  CHECK(back.flat() == net.flat());
  nn::MlpWorkspace a(net.sizes(), 50), b(net.sizes(), 50);
  a.input(50).setRandom();
  b.input(50) = a.input(50);
  CHECK(nn::Matrix(a.forward(net, 50)) == nn::Matrix(b.forward(back, 50)));
  // Row-major on the wire: weight[o * inputs + i] = W(o, i).
  CHECK(ck.network().layers(0).weight(1 * 5 + 3) == net.weight(0)(1, 3));

  // A corrupt file is refused with its name.
  { std::ofstream(dir / "bad.pb") << "not a checkpoint at all \x01\x02"; }
  CHECK_THROWS_WITH(dqn::read_checkpoint(dir / "bad.pb"), Catch::Contains("bad.pb"));
  v1::Network broken = ck.network();
  broken.mutable_layers(1)->set_inputs(7);
  CHECK_THROWS_WITH(dqn::network_from_proto(broken, "x.pb"), Catch::Contains("layer 1"));
  fs::remove_all(dir);
}

TEST_CASE("dqn: the target network is copied exactly at its interval") {
  const fs::path dir = fresh_dir("target");
  dqn::TrainOptions opt;
  opt.config = tiny({"dqn.total_timesteps=1700", "dqn.target_update_interval=400", "eval.every_steps=0"});
  opt.run_dir = dir;
  std::vector<std::int64_t> steps;
  bool equal = true;
  opt.on_target_update = [&](std::int64_t step, const nn::Vector& online, const nn::Vector& target) {
    steps.push_back(step);
    equal = equal && online == target;
  };
  const auto r = dqn::train(opt);
  CHECK(r.complete);
  CHECK(steps == std::vector<std::int64_t>{400, 800, 1200, 1600});
  CHECK(equal);
  fs::remove_all(dir);
}

TEST_CASE("dqn: a run interrupted and resumed equals the uninterrupted run") {
  for (const char* threads : {"1", "2"}) {
    INFO("threads " << threads);
    const std::vector<std::string> o{std::string("dqn.threads=") + threads};
    const fs::path a = fresh_dir(std::string("whole") + threads), b = fresh_dir(std::string("split") + threads);
    train_whole_and_split(o, a, b);
    check_same_training(a, b);
    CHECK(read_text(a / "config.yaml") == read_text(b / "config.yaml"));
    fs::remove_all(a);
    fs::remove_all(b);
  }
}

TEST_CASE("dqn: a stop request during the last episode still completes the run") {
  // The request arrives at the last step (its target update): nothing is left to train, so the
  // run writes its summary instead of a checkpoint that --resume would refuse as complete.
  const fs::path dir = fresh_dir("stop-at-end");
  std::atomic<bool> interrupt{false};
  dqn::TrainOptions opt;
  opt.config = tiny({"dqn.total_timesteps=800", "dqn.target_update_interval=400", "eval.every_steps=400"});
  opt.run_dir = dir;
  opt.interrupt = &interrupt;
  opt.on_target_update = [&](std::int64_t step, const nn::Vector&, const nn::Vector&) {
    if (step == 800) interrupt = true;
  };
  const auto r = dqn::train(opt);
  CHECK(interrupt.load());
  CHECK(r.complete);
  CHECK(r.total_steps == 800);
  CHECK(fs::exists(dir / "summary.json"));
  fs::remove_all(dir);
}

TEST_CASE("dqn: a finished run folder is not overwritten") {
  const fs::path dir = fresh_dir("twice");
  dqn::TrainOptions opt;
  opt.config = tiny({"dqn.total_timesteps=300", "eval.every_steps=0"});
  opt.run_dir = dir;
  REQUIRE(dqn::train(opt).complete);
  CHECK_THROWS_WITH(dqn::train(opt), Catch::Contains("already holds a complete run"));
  fs::remove_all(dir);
}

TEST_CASE("dqn: bad configurations are refused naming the file and the key") {
  auto error_of = [](const std::vector<std::string>& o) {
    try {
      tiny(o);
    } catch (const base::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  CHECK_THAT(error_of({"dqn.gamma=1.5"}), Catch::Contains("tiny.yaml") && Catch::Contains("dqn.gamma"));
  CHECK_THAT(error_of({"dqn.learning_rate=-1"}), Catch::Contains("dqn.learning_rate"));
  CHECK_THAT(error_of({"dqn.batchsize=64"}), Catch::Contains("unknown") && Catch::Contains("dqn.batchsize"));
  CHECK_THAT(error_of({"dqn.train_freq=[1, fortnight]"}), Catch::Contains("dqn.train_freq") && Catch::Contains("fortnight"));
  CHECK_THAT(error_of({"dqn.net_arch=[]"}), Catch::Contains("dqn.net_arch"));
  CHECK_THAT(error_of({"dqn.gradient_steps=0"}), Catch::Contains("dqn.gradient_steps"));
  CHECK_THAT(error_of({"dqn.tau=0"}), Catch::Contains("dqn.tau"));
  CHECK_THAT(error_of({"dqn.init=magic"}), Catch::Contains("dqn.init") && Catch::Contains("magic"));
  CHECK_THAT(error_of({"eval.theta0_deg=[10]"}), Catch::Contains("eval.theta0_deg"));
  CHECK_THAT(error_of({"dqn.batch_size=big"}), Catch::Contains("dqn.batch_size") && Catch::Contains("wrong type"));
  CHECK_THAT(error_of({"model.U=-3"}), Catch::Contains("U"));
  CHECK_THAT(error_of({"surprise=1"}), Catch::Contains("surprise"));
  CHECK_THAT(error_of({"dqn.observation_history=0"}), Catch::Contains("dqn.observation_history"));
  CHECK_THAT(error_of({"dqn.observation_history=65"}), Catch::Contains("dqn.observation_history"));
  CHECK(error_of({}) == "accepted");
  // The paper's file reads as the paper's numbers.
  const auto paper = dqn::read_run_config(
      base::load_config(fs::path(PENDULUM_SOURCE_ROOT_DIR) / "config/dqn-paper.yaml"), "dqn-paper.yaml");
  CHECK(paper.dqn.batch_size == 1024);
  CHECK(paper.dqn.gamma == 0.995);
  CHECK(paper.dqn.train_freq_unit == dqn::TrainFrequencyUnit::episode);
  CHECK(paper.dqn.gradient_steps == -1);
  CHECK(paper.dqn.epsilon(0) == Approx(0.17787752200089602));
  CHECK(paper.dqn.epsilon(149999) == Approx(0.17787752200089602));
  CHECK(paper.eval.theta0_rad().front() == Approx(10 * M_PI / 180));
  CHECK(paper.eval.theta0_rad().back() == Approx(-10 * M_PI / 180));
}

TEST_CASE("dqn: a randomised run is reproducible, resumes exactly and records its ranges") {
  const std::vector<std::string> o{"model.randomize.factor=[0.8, 1.2]", "model.randomize.action_delay_s=[0, 0.02]",
                                   "model.randomize.measurement_noise_sigma_theta=[0, 0.0175]"};
  const fs::path a = fresh_dir("rand-whole"), b = fresh_dir("rand-split"), c = fresh_dir("rand-again"),
                 n = fresh_dir("rand-none");
  train_whole_and_split(o, a, b);
  dqn::TrainOptions again;
  again.config = tiny(o);
  again.run_dir = c;
  REQUIRE(dqn::train(again).complete);
  dqn::TrainOptions plain;
  plain.config = tiny();
  plain.run_dir = n;
  REQUIRE(dqn::train(plain).complete);
  check_same_training(a, b);
  check_same_training(a, c);

  const auto ca = dqn::read_checkpoint(a / "last.pb"), cn = dqn::read_checkpoint(n / "last.pb");
  // The drawn plants make a difference: the replay holds other transitions than the nominal run's.
  CHECK(ca.replay().SerializeAsString() != cn.replay().SerializeAsString());
  CHECK(learning_rows(a / "learning.csv") != learning_rows(n / "learning.csv"));
  // Recorded: the checkpoints, config.yaml, plant.yaml and summary.json name the ranges.
  const std::string ranges = "M_cart x[0.8, 1.2]";
  CHECK_THAT(ca.randomization(), Catch::Contains(ranges) && Catch::Contains("action_delay_s [0, 0.02]"));
  CHECK_THAT(dqn::read_checkpoint(a / "best.pb").randomization(), Catch::Contains(ranges));
  CHECK(cn.randomization().empty());
  CHECK_THAT(read_text(a / "config.yaml"), Catch::Contains("randomize"));
  CHECK_THAT(read_text(a / "plant.yaml"), Catch::Contains(ranges));
  CHECK_THAT(read_text(a / "summary.json"), Catch::Contains("\"randomize\": \"M_cart x[0.8, 1.2]"));
  CHECK_THAT(read_text(n / "summary.json"), !Catch::Contains("randomize"));
  for (const auto& d : {a, b, c, n}) fs::remove_all(d);
}

TEST_CASE("dqn: randomisation over a daemon is refused naming the keys") {
  try {
    tiny({"model.randomize.omega=[0.9, 1.1]", "env.endpoint=tcp://127.0.0.1:10010"});
    FAIL("accepted");
  } catch (const base::ConfigError& e) {
    CHECK_THAT(e.what(), Catch::Contains("tiny.yaml") && Catch::Contains("env.endpoint") &&
                             Catch::Contains("model.randomize"));
  }
}

TEST_CASE("dqn: the observation history stacks the last k observations, newest first") {
  auto obs = [](double v) { return sim::Observation{v, v + 0.1, v + 0.2, v + 0.3, v + 0.4}; };
  dqn::ObservationHistory h(dqn::InputLayout{3});
  REQUIRE(h.size() == 15);
  const float* p = h.reset(obs(1));
  for (int i = 0; i < 15; ++i) CHECK(p[i] == float(1 + 0.1 * (i % 5)));  // the first fills every slot
  h.push(obs(2), 0);
  p = h.push(obs(3), 2);
  for (int i = 0; i < 5; ++i) {
    CHECK(p[i] == float(3 + 0.1 * i));       // t
    CHECK(p[5 + i] == float(2 + 0.1 * i));   // t-1
    CHECK(p[10 + i] == float(1 + 0.1 * i));  // t-2
  }
  p = h.reset(obs(7));  // a new episode forgets the old one
  for (int i = 0; i < 15; ++i) CHECK(p[i] == float(7 + 0.1 * (i % 5)));
  dqn::ObservationHistory one(dqn::InputLayout{1});
  p = one.reset(obs(1));
  p = one.push(obs(4), 0);
  for (int i = 0; i < 5; ++i) CHECK(p[i] == float(4 + 0.1 * i));
  CHECK(one.size() == 5);
  CHECK_THROWS(dqn::ObservationHistory(dqn::InputLayout{0}));
}

TEST_CASE("dqn: an ensemble acts on the sum of its networks' Q-values") {
  std::mt19937_64 rng(7);
  nn::Mlp a({6, 16, 3}), b({6, 16, 3});
  nn::initialise(a, nn::Init::pytorch, rng);
  nn::initialise(b, nn::Init::pytorch, rng);
  const dqn::InputLayout layout{1, true};
  dqn::GreedyPolicy ensemble({&a, &b}, layout, "test");
  dqn::ObservationHistory h(layout);  // the input the ensemble builds, rebuilt here
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  nn::Vector x, y;
  int differs_from_a = 0, last = 1;
  for (int i = 0; i < 200; ++i) {
    const sim::Observation o{u(rng), u(rng), u(rng), u(rng), u(rng)};
    const float* input = i == 0 ? h.reset(o) : h.push(o, last);
    const float* qa = nn::q_values(a, input, x, y);
    float q[3] = {qa[0], qa[1], qa[2]};
    const float* qb = nn::q_values(b, input, x, y);
    for (int k = 0; k < 3; ++k) q[k] += qb[k];
    const int got = ensemble(o);
    REQUIRE(got == int(std::max_element(q, q + 3) - q));
    differs_from_a += got != nn::argmax_action(a, input, x, y);
    last = got;
  }
  CHECK(differs_from_a > 0);  // the two networks disagree somewhere, so the sum matters
  nn::Mlp wide({12, 16, 3});
  CHECK_THROWS_AS(dqn::GreedyPolicy({&a, &wide}, layout, "test"), std::invalid_argument);
}

TEST_CASE("dqn: with the last action, each observation of the input is followed by the action that led to it") {
  auto obs = [](double v) { return sim::Observation{v, v + 0.1, v + 0.2, v + 0.3, v + 0.4}; };
  dqn::ObservationHistory h(dqn::InputLayout{3, true});
  REQUIRE(h.size() == 18);
  const float* p = h.reset(obs(1));
  for (int s = 0; s < 3; ++s) {
    for (int i = 0; i < 5; ++i) CHECK(p[6 * s + i] == float(1 + 0.1 * i));
    CHECK(p[6 * s + 5] == 0.0f);  // the motor is off at an episode's start
  }
  h.push(obs(2), 0);      // -U led to obs(2)
  p = h.push(obs(3), 2);  // +U led to obs(3)
  CHECK(p[0] == 3.0f);
  CHECK(p[5] == 1.0f);    // t: +U
  CHECK(p[6] == 2.0f);
  CHECK(p[11] == -1.0f);  // t-1: -U
  CHECK(p[12] == 1.0f);
  CHECK(p[17] == 0.0f);   // t-2: the start
  p = h.push(obs(4), 1);
  CHECK(p[5] == 0.0f);    // 0 V
  CHECK(p[11] == 1.0f);
  CHECK(p[17] == -1.0f);
  p = h.reset(obs(8));    // a new episode forgets the old actions too
  for (int s = 0; s < 3; ++s) {
    CHECK(p[6 * s] == 8.0f);
    CHECK(p[6 * s + 5] == 0.0f);
  }
  dqn::ObservationHistory one(dqn::InputLayout{1, true});
  one.reset(obs(1));
  p = one.push(obs(5), 0);
  CHECK(one.size() == 6);
  CHECK(p[0] == 5.0f);
  CHECK(p[5] == -1.0f);
}

TEST_CASE("dqn: training stores with each observation the action that led to it, and a resume cannot change the input") {
  constexpr int H = 5, S = 6, N = H * S;  // 5 slots of 6: 30 inputs, as many as 6 observations without actions
  const std::vector<std::string> o{"dqn.observation_history=5", "dqn.observe_last_action=true",
                                   "dqn.total_timesteps=1500"};  // buffer 2000: no wrap
  const fs::path a = fresh_dir("last-action");
  dqn::TrainOptions opt;
  opt.config = tiny(o);
  opt.run_dir = a;
  REQUIRE(dqn::train(opt).complete);
  const auto last = dqn::read_checkpoint(a / "last.pb");
  CHECK(last.observation().last_action());
  const auto& r = last.replay();
  REQUIRE(r.observation_size() == N);
  REQUIRE(r.added() == 1500);
  auto obs = [&](int i, int j) { return r.observations(N * i + j); };
  auto next = [&](int i, int j) { return r.next_observations(N * i + j); };
  int episodes = 1, starts_ok = 0;
  for (int i = 0; i < 1500; ++i) {
    const int action = static_cast<unsigned char>(r.actions()[std::size_t(i)]);
    REQUIRE(next(i, S - 1) == float(action - 1));  // the action taken at obs(i) led to next(i)
    for (int j = 0; j < N - S; ++j) REQUIRE(next(i, S + j) == obs(i, j));  // the rest moved one slot back
    if (i + 1 == 1500) break;
    bool same = true;
    for (int j = 0; same && j < N; ++j) same = obs(i + 1, j) == next(i, j);
    if (!same) {  // a new episode: its first observation in every slot, with 0 V
      ++episodes;
      bool start = true;
      for (int j = 0; j < N; ++j) start = start && obs(i + 1, j) == (j % S == S - 1 ? 0.0f : obs(i + 1, j % S));
      starts_ok += start;
    }
  }
  for (int s = 0; s < H; ++s) CHECK(obs(0, S * s + S - 1) == 0.0f);
  CHECK(episodes >= 7);  // 200-step episodes, more where the cart left the track
  CHECK(starts_ok == episodes - 1);

  // A resume may not change the input, not even to a layout of the same size (6 observations).
  for (const auto& changed : std::vector<std::vector<std::string>>{
           {"dqn.observation_history=6", "dqn.total_timesteps=2000"},
           {"dqn.observation_history=5", "dqn.total_timesteps=2000"}}) {
    dqn::TrainOptions more;
    more.config = tiny(changed);
    more.run_dir = a;
    more.resume = true;
    try {
      dqn::train(more);
      FAIL("a resume with another input layout was accepted");
    } catch (const base::ConfigError& e) {
      CHECK_THAT(e.what(), Catch::Contains("dqn.observe_last_action") && Catch::Contains("start a new run"));
    }
  }
  fs::remove_all(a);
}

TEST_CASE("dqn: a run with an observation history records it, evaluates with it and resumes exactly") {
  const std::vector<std::string> o{"dqn.observation_history=3"};
  const fs::path a = fresh_dir("hist-whole"), b = fresh_dir("hist-split");
  dqn::TrainOptions whole;
  whole.config = tiny(o);
  whole.run_dir = a;
  REQUIRE(dqn::train(whole).complete);
  const auto best = dqn::read_checkpoint(a / "best.pb");
  const nn::Mlp net = dqn::network_from_proto(best.network(), "best.pb");
  CHECK(net.input_size() == 15);
  CHECK(best.observation().history() == 3);
  REQUIRE(best.observation().names_size() == 15);
  CHECK(best.observation().names(0) == "x");
  CHECK(best.observation().names(5) == "x[t-1]");
  CHECK(best.observation().names(14) == "thetadot[t-2]");
  CHECK(best.observation().units_size() == 15);
  CHECK(dqn::input_layout(best, net, "best.pb").history == 3);
  CHECK_FALSE(dqn::input_layout(best, net, "best.pb").last_action);
  // The layout and the network must agree.
  v1::DqnCheckpoint wrong = best;
  wrong.mutable_observation()->set_history(2);
  CHECK_THROWS_AS(dqn::input_layout(wrong, net, "wrong.pb"), base::ConfigError);
  wrong = best;
  wrong.mutable_observation()->set_last_action(true);  // 18 inputs, not the network's 15
  CHECK_THROWS_AS(dqn::input_layout(wrong, net, "wrong.pb"), base::ConfigError);
  // eval of best.pb reproduces the score recorded during training (the history reset per episode).
  dqn::EnvironmentSource envs(whole.config.env);
  CHECK(dqn::evaluate_policy({&net}, {3}, envs.evaluation(), whole.config.eval).score == Approx(best.score()).epsilon(1e-12));

  dqn::TrainOptions first = whole;
  first.run_dir = b;
  first.stop_after_steps = 1300;
  REQUIRE_FALSE(dqn::train(first).complete);
  dqn::TrainOptions rest;
  rest.config = tiny(o);
  rest.run_dir = b;
  rest.resume = true;
  REQUIRE(dqn::train(rest).complete);
  const auto ca = dqn::read_checkpoint(a / "last.pb"), cb = dqn::read_checkpoint(b / "last.pb");
  CHECK(ca.network().SerializeAsString() == cb.network().SerializeAsString());
  CHECK(read_text(a / "inference.csv") == read_text(b / "inference.csv"));

  // Without a history (the default), checkpoints carry no history field: files as before.
  const fs::path c = fresh_dir("hist-none");
  dqn::TrainOptions plain;
  plain.config = tiny({"dqn.total_timesteps=1000"});
  plain.run_dir = c;
  REQUIRE(dqn::train(plain).complete);
  const auto p = dqn::read_checkpoint(c / "best.pb");
  CHECK(p.observation().history() == 0);
  CHECK_FALSE(p.observation().last_action());
  CHECK(p.observation().names_size() == 5);
  CHECK(dqn::network_from_proto(p.network(), "best.pb").input_size() == 5);
  for (const auto& d : {a, b, c}) fs::remove_all(d);
}
