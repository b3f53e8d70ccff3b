#include "pendulum/experiment/run_folder.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

#include "pendulum/base/config.hpp"
#include "pendulum/base/files.hpp"
#include "pendulum/base/version.hpp"

namespace pendulum::experiment {
namespace fs = std::filesystem;

namespace {

constexpr const char* kLearningHeader = "episode,return,length,cumulative_steps,wall_s,epsilon\n";
constexpr const char* kInferenceHeader = "train_step,episode_index,theta0,return,length\n";
constexpr const char* kTrajectoryHeader = "episode_index,theta0,step,t,x,xdot,theta,thetadot,action,voltage,reward\n";

std::string number(double v) { return std::isfinite(v) ? fmt::format("{}", v) : std::string("null"); }

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      out += fmt::format("\\u{:04x}", int(c));
      continue;
    }
    out += c;
  }
  return out + "\"";
}

void refuse_existing_run(const fs::path& dir, const std::string& checkpoint_name) {
  if (fs::exists(dir / "summary.json"))
    throw base::ConfigError(fmt::format(
        "{} already holds a complete run (summary.json exists); to train it further use --resume {} with a larger "
        "total (e.g. --set dqn.total_timesteps=N, --set qlearning.episodes=N), or choose another --run-dir",
        dir.string(), dir.string()));
  if (fs::exists(dir / checkpoint_name))
    throw base::ConfigError(fmt::format(
        "{} already holds an unfinished run ({} exists); continue it with --resume {} or choose another --run-dir",
        dir.string(), checkpoint_name, dir.string()));
}

void write_all(std::FILE* f, const std::string& s) {
  if (std::fwrite(s.data(), 1, s.size(), f) != s.size()) throw std::runtime_error("cannot write a CSV row");
}

}  // namespace

Json& Json::set(const std::string& key, Value v) {
  for (auto& [k, old] : items_)
    if (k == key) {
      old = std::move(v);
      return *this;
    }
  items_.emplace_back(key, std::move(v));
  return *this;
}

std::string Json::text() const {
  std::string out = "{";
  for (const auto& [k, v] : items_) {
    out += (out.size() > 1 ? ", " : "") + quoted(k) + ": ";
    std::visit(
        [&](const auto& x) {
          using T = std::decay_t<decltype(x)>;
          if constexpr (std::is_same_v<T, std::nullptr_t>) out += "null";
          else if constexpr (std::is_same_v<T, bool>) out += x ? "true" : "false";
          else if constexpr (std::is_same_v<T, double>) out += number(x);
          else if constexpr (std::is_same_v<T, std::string>) out += quoted(x);
          else if constexpr (std::is_same_v<T, std::vector<double>>) {
            out += "[";
            for (std::size_t i = 0; i < x.size(); ++i) out += (i ? ", " : "") + number(x[i]);
            out += "]";
          } else out += std::to_string(x);
        },
        v);
  }
  return out + "}\n";
}

RunFolder::RunFolder(fs::path dir) : dir_(std::move(dir)) {}
RunFolder::RunFolder(RunFolder&& o) noexcept
    : dir_(std::move(o.dir_)), learning_(std::exchange(o.learning_, nullptr)),
      inference_(std::exchange(o.inference_, nullptr)) {}
RunFolder& RunFolder::operator=(RunFolder&& o) noexcept {
  std::swap(dir_, o.dir_);
  std::swap(learning_, o.learning_);
  std::swap(inference_, o.inference_);
  return *this;
}
RunFolder::~RunFolder() {
  if (learning_) std::fclose(learning_);
  if (inference_) std::fclose(inference_);
}

RunFolder RunFolder::start(const fs::path& dir, const std::string& checkpoint_name) {
  fs::create_directories(dir);
  refuse_existing_run(dir, checkpoint_name);
  for (const char* f : {"learning.csv", "inference.csv", "train.log"}) fs::remove(dir / f);
  RunFolder r(dir);
  r.open_csvs();
  return r;
}

RunFolder RunFolder::resume(const fs::path& dir, const fs::path& from, const std::string& checkpoint_name,
                            CsvBytes keep) {
  fs::create_directories(dir);
  if (!fs::equivalent(dir, from)) {
    refuse_existing_run(dir, checkpoint_name);
    for (const auto& e : fs::directory_iterator(from))
      if (e.is_regular_file() && e.path().filename() != "summary.json")
        fs::copy_file(e.path(), dir / e.path().filename(), fs::copy_options::overwrite_existing);
  }
  for (auto [name, bytes] : {std::pair{"learning.csv", keep.learning}, std::pair{"inference.csv", keep.inference}})
    if (fs::exists(dir / name) && fs::file_size(dir / name) > bytes) fs::resize_file(dir / name, bytes);
  fs::remove(dir / "summary.json");
  RunFolder r(dir);
  r.open_csvs();
  return r;
}

void RunFolder::open_csvs() {
  for (auto [slot, name, header] : {std::tuple{&learning_, "learning.csv", kLearningHeader},
                                    std::tuple{&inference_, "inference.csv", kInferenceHeader}}) {
    std::FILE* f = std::fopen((dir_ / name).c_str(), "a");
    if (!f) throw std::runtime_error((dir_ / name).string() + ": cannot open for appending");
    *slot = f;
    std::setvbuf(f, nullptr, _IOFBF, 1 << 20);
    std::fseek(f, 0, SEEK_END);
    if (std::ftell(f) == 0) write_all(f, header);
  }
}

void RunFolder::write_config(const std::string& yaml) { base::write_file_atomically(dir_ / "config.yaml", yaml); }

void RunFolder::learning_row(const LearningRow& r) {
  write_all(learning_, fmt::format("{},{:.9g},{:.9g},{},{:.3f},{:.6g}\n", r.episode, r.normalised_return,
                                   r.length, r.cumulative_steps, r.wall_s, r.epsilon));
}

void RunFolder::inference_rows(std::uint64_t train_step, const EvalResult& result) {
  write_all(inference_, inference_csv_rows(train_step, result));
}

CsvBytes RunFolder::flush() {
  if (std::fflush(learning_) != 0 || std::fflush(inference_) != 0)
    throw std::runtime_error(dir_.string() + ": cannot write the CSV files");
  return {std::uint64_t(std::ftell(learning_)), std::uint64_t(std::ftell(inference_))};
}

void RunFolder::write_summary(const Json& summary) {
  flush();
  Json with_program = summary;  // which build made the run: results stay traceable to a commit
  with_program.set("program_version", std::string(base::build_version()));
  base::write_file_atomically(dir_ / "summary.json", with_program.text());
}

std::string client_name(const std::string& program, const fs::path& folder_or_file) {
  fs::path p = folder_or_file.lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p.empty() ? program : program + " " + p.filename().string();
}

std::string inference_csv_header() { return kInferenceHeader; }

std::string inference_csv_rows(std::uint64_t train_step, const EvalResult& r) {
  std::string out;
  for (const auto& e : r.episodes)
    out += fmt::format("{},{},{},{},{}\n", train_step, e.index, e.theta0, e.normalised_return, e.length);
  return out;
}

void write_inference_csv(const fs::path& path, std::uint64_t train_step, const EvalResult& r) {
  base::write_file_atomically(path, kInferenceHeader + inference_csv_rows(train_step, r));
}

void write_trajectory_csv(const fs::path& path, const std::vector<TrajectoryRow>& rows) {
  std::string out = kTrajectoryHeader;
  for (const auto& w : rows)
    out += fmt::format("{},{},{},{},{},{},{},{},{},{},{}\n", w.episode_index, w.theta0, w.step, w.t, w.state.x,
                       w.state.xdot, w.state.theta, w.state.thetadot, w.action, w.voltage, w.reward);
  base::write_file_atomically(path, out);
}

}  // namespace pendulum::experiment
