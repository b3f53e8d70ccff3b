#include "pendulum/sysid/recording.hpp"

#include <fmt/format.h>

#include <sstream>

#include "pendulum/v1/lli.pb.h"

namespace pendulum::sysid {

namespace {
constexpr const char* kMagic = "# pendulum-sysid recording 1";
constexpr const char* kColumns =
    "segment,sequence,timestamp_ns,gap,x,xdot,theta,thetadot,applied_voltage,"
    "limit_reached,watchdog_fired,fault_latched,clipped_command,resetting";

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, sep)) out.push_back(field);
  if (!line.empty() && line.back() == sep) out.emplace_back();
  return out;
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}
}  // namespace

RecordingWriter::RecordingWriter(const std::filesystem::path& file, const std::string& experiment,
                                 const v1::Info& info,
                                 const std::map<std::string, std::string>& notes)
    : file_(file) {
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  out_.open(file);
  if (!out_) throw RecordingError(fmt::format("{}: cannot write", file.string()));
  out_ << kMagic << "\n";
  out_ << "# experiment: " << experiment << "\n";
  out_ << "# backend: " << env::backend_name(info) << "\n";
  out_ << "# mode: " << (env::lockstep(info) ? "lockstep" : "real_time") << "\n";
  out_ << "# build_version: " << info.build_version() << "\n";
  out_ << fmt::format("# dt: {:.17g}\n# max_voltage: {:.17g}\n# soft_limit: {:.17g}\n", info.dt(),
                      info.max_voltage(), info.soft_limit());
  if (const auto model = env::model_of(info)) {
    out_ << fmt::format("# action_delay_s: {:.17g}\n", info.model().action_delay_s());
    out_ << fmt::format("# action_noise_percent: {:.17g}\n", info.model().action_noise_percent());
    out_ << "# model.kind: " << sim::to_string(model->model) << "\n";
    for (const auto& name : sim::parameter_names())
      out_ << fmt::format("# model.{}: {:.17g}\n", name, sim::get_parameter(*model, name));
  }
  for (const auto& [k, v] : notes) out_ << "# " << k << ": " << v << "\n";
  out_ << kColumns << "\n";
  out_.flush();
}

void RecordingWriter::write(const v1::Observation& o, int segment) {
  std::uint64_t gap = 0;
  if (segment == last_segment_ && last_sequence_ && o.sequence() > *last_sequence_ + 1)
    gap = o.sequence() - *last_sequence_ - 1;
  const auto& f = o.flags();
  const auto& s = o.state();
  out_ << fmt::format("{},{},{},{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:d},{:d},{:d},{:d},{:d}\n",
                      segment, o.sequence(), o.timestamp_ns(), gap, s.x(), s.xdot(), s.theta(),
                      s.thetadot(), o.applied_voltage(), f.limit_reached(), f.watchdog_fired(),
                      f.fault_latched(), f.clipped_command(), f.resetting());
  out_.flush();
  if (!out_) throw RecordingError(fmt::format("{}: write failed", file_.string()));
  last_sequence_ = o.sequence();
  last_segment_ = segment;
  ++rows_;
}

Recording read_recording(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw RecordingError(fmt::format("{}: cannot read", file.string()));
  Recording r;
  r.file = file;
  std::string line;
  if (!std::getline(in, line) || trim(line) != kMagic)
    throw RecordingError(fmt::format("{}: not a pendulum-sysid recording (first line should be '{}')",
                                     file.string(), kMagic));
  std::map<std::string, std::string> header;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.rfind("# ", 0) != 0) break;
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    header[trim(line.substr(2, colon - 2))] = trim(line.substr(colon + 1));
  }
  if (trim(line) != kColumns)
    throw RecordingError(fmt::format("{}:{}: expected the column line '{}'", file.string(), line_no, kColumns));
  const auto number = [&](const std::string& key, double fallback) {
    const auto it = header.find(key);
    if (it == header.end()) return fallback;
    try {
      return std::stod(it->second);
    } catch (const std::exception&) {
      throw RecordingError(fmt::format("{}: header '{}: {}' is not a number", file.string(), key, it->second));
    }
  };
  r.experiment = header.count("experiment") ? header["experiment"] : "telemetry";
  r.backend = header["backend"];
  r.lockstep = header["mode"] != "real_time";
  r.dt = number("dt", r.dt);
  r.max_voltage = number("max_voltage", r.max_voltage);
  r.soft_limit = number("soft_limit", r.soft_limit);
  r.action_delay_s = number("action_delay_s", 0.0);
  if (header.count("model.kind")) {
    sim::Parameters p;
    p.model = sim::parse_model_kind(header["model.kind"]);
    for (const auto& name : sim::parameter_names()) sim::set_parameter(p, name, number("model." + name, sim::get_parameter(p, name)));
    r.model = p;
  }
  for (const auto& [k, v] : header)
    if (k.rfind("model.", 0) != 0) r.notes[k] = v;
  while (std::getline(in, line)) {
    ++line_no;
    if (trim(line).empty()) continue;
    const auto f = split(trim(line), ',');
    if (f.size() != 14)
      throw RecordingError(fmt::format("{}:{}: {} fields, expected 14", file.string(), line_no, f.size()));
    try {
      Sample s;
      s.segment = std::stoi(f[0]);
      s.sequence = std::stoull(f[1]);
      s.timestamp_ns = std::stoull(f[2]);
      s.gap = std::stoull(f[3]);
      s.state = {std::stod(f[4]), std::stod(f[5]), std::stod(f[6]), std::stod(f[7])};
      s.applied_voltage = std::stod(f[8]);
      s.flags.limit_reached = f[9] == "1";
      s.flags.watchdog_fired = f[10] == "1";
      s.flags.fault_latched = f[11] == "1";
      s.flags.clipped_command = f[12] == "1";
      s.flags.resetting = f[13] == "1";
      r.samples.push_back(s);
    } catch (const std::exception&) {
      throw RecordingError(fmt::format("{}:{}: a field is not a number", file.string(), line_no));
    }
  }
  return r;
}

std::vector<double> voltage_after_rows(const Recording& r) {
  std::vector<double> v(r.samples.size(), 0.0);
  for (std::size_t i = 0; i + 1 < r.samples.size(); ++i) {
    if (r.samples[i + 1].segment != r.samples[i].segment) continue;
    v[i] = r.lockstep ? r.samples[i + 1].applied_voltage : r.samples[i].applied_voltage;
  }
  return v;
}

}  // namespace pendulum::sysid
