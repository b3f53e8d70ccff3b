#pragma once
// best.pb / last.pb: pendulum.v1.DqnCheckpoint (proto/pendulum/v1/dqn_checkpoint.proto).
#include <filesystem>
#include <string>

#include "pendulum/dqn/config.hpp"
#include "pendulum/nn/mlp.hpp"
#include "pendulum/v1/dqn_checkpoint.pb.h"

namespace pendulum::dqn {

inline constexpr unsigned kCheckpointFormatVersion = 1;

// Hidden layers ReLU, last layer identity; weights row-major (numpy's W @ x).
void network_to_proto(const nn::Mlp& net, v1::Network* out);
// Refuses inconsistent shapes or activations other than the ones this library computes.
nn::Mlp network_from_proto(const v1::Network& in, const std::string& source);

// The names and units of every input of `layout` (dqn.observation_history, dqn.observe_last_action).
void fill_observation_layout(v1::ObservationLayout* out, double amplitude_V, InputLayout layout);
// The checkpoint's input layout (observation.history, 0 read as 1; observation.last_action),
// checked against the network's input size; throws ConfigError naming `source` if they disagree.
InputLayout input_layout(const v1::DqnCheckpoint& checkpoint, const nn::Mlp& net, const std::string& source);

// Atomic (temporary file + fsync + rename): a crash leaves the previous file intact.
void write_checkpoint(const std::filesystem::path& path, const v1::DqnCheckpoint& checkpoint);
// Throws std::runtime_error naming the file for unreadable, corrupt or unknown-version files.
v1::DqnCheckpoint read_checkpoint(const std::filesystem::path& path);

}  // namespace pendulum::dqn
