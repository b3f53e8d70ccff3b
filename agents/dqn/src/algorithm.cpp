#include "pendulum/dqn/algorithm.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "pendulum/dqn/checkpoint.hpp"
#include "pendulum/dqn/evaluation.hpp"

namespace pendulum::dqn {
namespace {

// Seed roles: every random stream of a run derives from (seed, role) and nothing else.
enum : std::uint64_t { kInitRole = 11, kExploreRole = 12, kSampleRole = 13 };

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

}  // namespace

LearnerConfig learner_config(const DqnConfig& c) {
  LearnerConfig lc;
  lc.sizes = {c.input_layout().size()};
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
  return lc;
}

TrainingState::TrainingState(const RunConfig& rc)
    : learner(learner_config(rc.dqn), derive_seed(rc.seed, kInitRole, 0)),
      buffer(rc.dqn.buffer_size, rc.dqn.input_layout().size()),
      explore_rng(derive_seed(rc.seed, kExploreRole, 0)),
      sample_rng(derive_seed(rc.seed, kSampleRole, 0)) {}

Dqn::Dqn(const RunConfig& rc) : c_(rc.dqn), state_(rc), indices_(std::size_t(rc.dqn.batch_size)) {}

int Dqn::act(const float* observation) {
  // ε-greedy; only random actions before learning_starts.
  Counters& k = state_.counters;
  if (k.total_steps < c_.learning_starts || unit_(state_.explore_rng) < epsilon())
    return random_action_(state_.explore_rng);
  return state_.learner.greedy_action(observation);
}

void Dqn::step(const float* observation, int action, float reward, const float* next_observation,
               bool terminated, bool truncated) {
  Counters& k = state_.counters;
  // The paper's SB3 stored time-limit ends as terminal (time_limit_as_terminal).
  const bool done = terminated || (c_.time_limit_as_terminal && truncated);
  state_.buffer.add(observation, action, reward, next_observation, done);
  ++k.total_steps;
  ++k.steps_since_training;
  if (k.total_steps % c_.target_update_interval == 0) {
    state_.learner.update_target(c_.tau);
    if (on_target_update) on_target_update(k.total_steps, state_.learner.online().flat(), state_.learner.target().flat());
  }
  if (c_.train_freq_unit == TrainFrequencyUnit::step && k.total_steps % c_.train_freq == 0 &&
      k.total_steps > c_.learning_starts)
    train(gradient_steps_now());
}

void Dqn::end_episode() {
  Counters& k = state_.counters;
  ++k.episodes;
  if (c_.train_freq_unit == TrainFrequencyUnit::episode && k.episodes % c_.train_freq == 0 &&
      k.total_steps > c_.learning_starts)
    train(gradient_steps_now());
}

std::int64_t Dqn::gradient_steps_now() const {
  return c_.gradient_steps > 0 ? std::int64_t(c_.gradient_steps) : state_.counters.steps_since_training;
}

// Gradient steps on uniform batches from the buffer.
void Dqn::train(std::int64_t gradient_steps) {
  for (std::int64_t g = 0; g < gradient_steps; ++g) {
    state_.buffer.sample(state_.sample_rng, indices_.data(), c_.batch_size);
    state_.learner.update(state_.buffer, indices_.data());
  }
  state_.counters.steps_since_training = 0;
}

void serialize(const TrainingState& s, v1::DqnCheckpoint* ck) {
  const Learner& learner = s.learner;
  const ReplayBuffer& buffer = s.buffer;
  network_to_proto(learner.online(), ck->mutable_network());
  network_to_proto(learner.target(), ck->mutable_target_network());
  auto* o = ck->mutable_optimizer();
  const auto& adam = learner.optimizer();
  o->set_steps(adam.steps);
  o->set_learning_rate(adam.config().learning_rate);
  o->set_beta1(adam.config().beta1);
  o->set_beta2(adam.config().beta2);
  o->set_eps(adam.config().eps);
  o->mutable_first_moment()->Assign(adam.m.data(), adam.m.data() + adam.m.size());
  o->mutable_second_moment()->Assign(adam.v.data(), adam.v.data() + adam.v.size());
  auto* rb = ck->mutable_replay();
  rb->set_capacity(buffer.capacity());
  rb->set_observation_size(buffer.observation_size());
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
    auto* t = ck->mutable_target_cache();
    t->set_target_version(tc.target_version);
    t->mutable_q()->Assign(tc.q.begin(), tc.q.end());
    t->mutable_serials()->Assign(tc.serial.begin(), tc.serial.end());
    t->mutable_versions()->Assign(tc.version.begin(), tc.version.end());
  }
  auto* r1 = ck->add_rngs();
  r1->set_role("explore");
  r1->set_state(rng_text(s.explore_rng));
  auto* r2 = ck->add_rngs();
  r2->set_role("sample");
  r2->set_state(rng_text(s.sample_rng));
  const Counters& k = s.counters;
  auto* n = ck->mutable_counters();
  n->set_total_steps(k.total_steps);
  n->set_episodes(k.episodes);
  n->set_gradient_steps(learner.gradient_steps());
  n->set_steps_since_training(k.steps_since_training);
  n->set_wall_s(k.wall_s);
  n->set_cpu_s(k.cpu_s);
  n->set_best_score(k.best_score);
  n->set_best_step(k.best_step);
  if (std::isfinite(k.best_selection_score)) n->set_best_selection_score(k.best_selection_score);
  n->set_first_target_step(k.first_target_step);
  n->set_first_target_wall_s(k.first_target_wall_s);
  n->set_last_score(k.last_score);
  n->set_evaluations(k.evaluations);
}

void restore(TrainingState& s, const v1::DqnCheckpoint& ck, const std::string& src) {
  Learner& learner = s.learner;
  ReplayBuffer& buffer = s.buffer;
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
  if (rb.capacity() != buffer.capacity() || rb.observation_size() != buffer.observation_size())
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
    if (r.role() == "explore") rng_restore(s.explore_rng, r.state(), src);
    else if (r.role() == "sample") rng_restore(s.sample_rng, r.state(), src);
  }
  const auto& n = ck.counters();
  Counters& k = s.counters;
  k.total_steps = n.total_steps();
  k.episodes = n.episodes();
  k.steps_since_training = n.steps_since_training();
  k.evaluations = n.evaluations();
  k.wall_s = n.wall_s();
  k.cpu_s = n.cpu_s();
  k.best_score = n.best_score();
  k.best_step = n.best_step();
  k.best_selection_score =
      n.has_best_selection_score() ? n.best_selection_score() : -std::numeric_limits<double>::infinity();
  k.last_score = n.last_score();
  k.first_target_step = n.first_target_step();
  k.first_target_wall_s = n.first_target_wall_s();
}

}  // namespace pendulum::dqn
