#pragma once
// best.pb / last.pb: pendulum.v1.DqnCheckpoint (proto/pendulum/v1/dqn_checkpoint.proto).
#include <filesystem>
#include <string>

#include "pendulum/nn/mlp.hpp"
#include "pendulum/v1/dqn_checkpoint.pb.h"

namespace pendulum::dqn {

inline constexpr unsigned kCheckpointFormatVersion = 1;

// Hidden layers ReLU, last layer identity; weights row-major (numpy's W @ x).
void network_to_proto(const nn::Mlp& net, v1::Network* out);
// Refuses inconsistent shapes or activations other than the ones this library computes.
nn::Mlp network_from_proto(const v1::Network& in, const std::string& source);

void fill_observation_layout(v1::ObservationLayout* out, double amplitude_V);

// Atomic (temporary file + fsync + rename): a crash leaves the previous file intact.
void write_checkpoint(const std::filesystem::path& path, const v1::DqnCheckpoint& checkpoint);
// Throws std::runtime_error naming the file for unreadable, corrupt or unknown-version files.
v1::DqnCheckpoint read_checkpoint(const std::filesystem::path& path);

}  // namespace pendulum::dqn
