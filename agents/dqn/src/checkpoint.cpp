#include "pendulum/dqn/checkpoint.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include "pendulum/base/config.hpp"
#include "pendulum/base/files.hpp"
#include "pendulum/sim/state.hpp"

namespace pendulum::dqn {

void network_to_proto(const nn::Mlp& net, v1::Network* out) {
  out->Clear();
  for (int l = 0; l < net.layer_count(); ++l) {
    auto* layer = out->add_layers();
    const auto W = net.weight(l);
    layer->set_inputs(int(W.cols()));
    layer->set_outputs(int(W.rows()));
    layer->set_activation(l + 1 < net.layer_count() ? "relu" : "identity");
    layer->mutable_weight()->Reserve(int(W.size()));
    for (Eigen::Index o = 0; o < W.rows(); ++o)
      for (Eigen::Index i = 0; i < W.cols(); ++i) layer->add_weight(W(o, i));
    const auto b = net.bias(l);
    for (Eigen::Index o = 0; o < b.size(); ++o) layer->add_bias(b[o]);
  }
}

nn::Mlp network_from_proto(const v1::Network& in, const std::string& source) {
  if (in.layers_size() == 0) throw std::runtime_error(source + ": the network has no layers");
  std::vector<int> sizes{in.layers(0).inputs()};
  for (int l = 0; l < in.layers_size(); ++l) {
    const auto& layer = in.layers(l);
    const std::string where = source + ": layer " + std::to_string(l);
    if (layer.inputs() != sizes.back())
      throw std::runtime_error(where + " has " + std::to_string(layer.inputs()) +
                               " inputs, the previous layer gives " + std::to_string(sizes.back()));
    if (layer.outputs() <= 0) throw std::runtime_error(where + " has no outputs");
    const std::string expected = l + 1 < in.layers_size() ? "relu" : "identity";
    if (layer.activation() != expected)
      throw std::runtime_error(where + " has activation '" + layer.activation() + "', expected '" +
                               expected + "'");
    if (layer.weight_size() != layer.inputs() * layer.outputs() || layer.bias_size() != layer.outputs())
      throw std::runtime_error(where + ": weight or bias size does not match its shape");
    sizes.push_back(layer.outputs());
  }
  nn::Mlp net(sizes);
  for (int l = 0; l < in.layers_size(); ++l) {
    const auto& layer = in.layers(l);
    auto W = net.weight(l);
    for (Eigen::Index o = 0; o < W.rows(); ++o)
      for (Eigen::Index i = 0; i < W.cols(); ++i) W(o, i) = layer.weight(int(o * W.cols() + i));
    auto b = net.bias(l);
    for (Eigen::Index o = 0; o < b.size(); ++o) b[o] = layer.bias(int(o));
  }
  return net;
}

void fill_observation_layout(v1::ObservationLayout* out, double amplitude_V, InputLayout layout) {
  out->Clear();
  std::vector<std::pair<const char*, const char*>> slot{
      {"x", "m"}, {"xdot", "m/s"}, {"cos_theta", "1"}, {"sin_theta", "1"}, {"thetadot", "rad/s"}};
  if (layout.last_action) slot.emplace_back("last_action", "1");
  for (int j = 0; j < layout.history; ++j) {
    const std::string suffix = j == 0 ? "" : "[t-" + std::to_string(j) + "]";
    for (const auto& [name, unit] : slot) {
      out->add_names(std::string(name).append(suffix));
      out->add_units(unit);
    }
  }
  for (const char* a : {"-U", "0", "+U"}) out->add_actions(a);
  out->set_amplitude_v(amplitude_V);
  // 1 and false are left out, so that checkpoints without them are byte for byte what they were.
  if (layout.history != 1) out->set_history(layout.history);
  if (layout.last_action) out->set_last_action(true);
}

InputLayout input_layout(const v1::DqnCheckpoint& checkpoint, const nn::Mlp& net, const std::string& source) {
  const InputLayout layout{std::max(1, int(checkpoint.observation().history())), checkpoint.observation().last_action()};
  if (net.input_size() != layout.size())
    throw base::ConfigError(source + ": the network has " + std::to_string(net.input_size()) +
                            " inputs, its observation layout stacks " + std::to_string(layout.history) +
                            " observation(s) of " + std::to_string(layout.slot()) +
                            (layout.last_action ? " (with the last action)" : ""));
  return layout;
}

void write_checkpoint(const std::filesystem::path& path, const v1::DqnCheckpoint& checkpoint) {
  std::string bytes;
  if (!checkpoint.SerializeToString(&bytes))
    throw std::runtime_error(path.string() + ": cannot serialise the checkpoint");
  base::write_file_atomically(path, bytes);
}

v1::DqnCheckpoint read_checkpoint(const std::filesystem::path& path) {
  // A wrong file is the caller's input: ConfigError (exit 2), not a runtime failure.
  if (std::filesystem::is_directory(path))
    throw base::ConfigError(path.string() + ": a folder, not a checkpoint; give a file in it: " +
                            (path / "best.pb").string() + " (the best network) or " + (path / "last.pb").string() +
                            " (the latest)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw base::ConfigError(path.string() + ": cannot open the checkpoint");
  std::stringstream ss;
  ss << in.rdbuf();
  if (ss.str().empty()) throw base::ConfigError(path.string() + ": an empty file, not a checkpoint");
  v1::DqnCheckpoint c;
  if (!c.ParseFromString(ss.str()))
    throw base::ConfigError(path.string() + ": not a pendulum.v1.DqnCheckpoint (corrupt or wrong file)");
  if (c.format_version() == 0)
    throw base::ConfigError(path.string() + ": not a pendulum-dqn checkpoint (no format version: another file, or "
                            "a corrupt one)");
  if (c.format_version() != kCheckpointFormatVersion)
    throw base::ConfigError(path.string() + ": checkpoint format version " +
                             std::to_string(c.format_version()) + ", this program reads " +
                             std::to_string(kCheckpointFormatVersion));
  return c;
}

}  // namespace pendulum::dqn
