#pragma once
// The run folder every agent writes (docs/evaluation.md describes the files):
//   config.yaml    the configuration as used (after --set)
//   learning.csv   episode,return,length,cumulative_steps,wall_s,epsilon (one row per episode/block)
//   inference.csv  train_step,episode_index,theta0,return,length (one row per evaluation episode)
//   train.log      what happened, with times
//   <checkpoint>   the agent's resumable state (it records the CSV sizes it belongs to)
//   summary.json   written last and atomically: its presence marks the run complete
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "pendulum/experiment/protocol.hpp"

namespace pendulum::experiment {

struct LearningRow {
  std::uint64_t episode;
  double normalised_return;
  double length;  // a mean when a row covers a block of episodes
  std::uint64_t cumulative_steps;
  double wall_s;
  double epsilon;
};

// Sizes of the CSV files at a checkpoint: a resume cuts them back to these.
struct CsvBytes {
  std::uint64_t learning = 0, inference = 0;
};

// A flat JSON object with typed values, written in insertion order (non-finite numbers as null).
class Json {
 public:
  using Value = std::variant<std::nullptr_t, bool, std::int64_t, std::uint64_t, double, std::string,
                             std::vector<double>>;
  Json& set(const std::string& key, Value v);
  std::string text() const;  // one line, shortest round-trip decimals

 private:
  std::vector<std::pair<std::string, Value>> items_;
};

class RunFolder {
 public:
  // A new run in `dir` (created if missing). Refuses a folder that holds a run (summary.json or
  // `checkpoint_name` exists); a folder whose start failed is reused, its CSVs and log replaced.
  static RunFolder start(const std::filesystem::path& dir, const std::string& checkpoint_name);
  // Continues the run whose checkpoint was read from `from` in `dir` (`from` or a new folder, which
  // gets copies of its files): the CSVs are cut back to `keep` (rows written after the checkpoint
  // belong to training it does not hold) and summary.json goes (the run is not complete again).
  static RunFolder resume(const std::filesystem::path& dir, const std::filesystem::path& from,
                          const std::string& checkpoint_name, CsvBytes keep);
  RunFolder(RunFolder&&) noexcept;
  RunFolder& operator=(RunFolder&&) noexcept;
  ~RunFolder();

  const std::filesystem::path& dir() const { return dir_; }
  std::filesystem::path file(const std::string& name) const { return dir_ / name; }

  void write_config(const std::string& yaml);
  void learning_row(const LearningRow& row);
  void inference_rows(std::uint64_t train_step, const EvalResult& result);
  CsvBytes flush();                    // both CSVs on disk; their sizes, for a checkpoint
  void write_summary(const Json& summary);  // last: marks the run complete

 private:
  RunFolder(std::filesystem::path dir);
  void open_csvs();
  std::filesystem::path dir_;
  std::FILE* learning_ = nullptr;
  std::FILE* inference_ = nullptr;
};

// "<program> <what> <folder name>", the name a program gives itself in the daemon's Hello (the
// daemon tells other clients who holds the lease by it), e.g. "pendulum-dqn train paper-12V".
std::string client_name(const std::string& program, const std::filesystem::path& folder_or_file);

// inference.csv rows of one evaluation (also `eval --out`).
std::string inference_csv_header();
std::string inference_csv_rows(std::uint64_t train_step, const EvalResult& result);
// A whole inference.csv or trajectory CSV, written atomically.
void write_inference_csv(const std::filesystem::path& path, std::uint64_t train_step,
                         const EvalResult& result);
void write_trajectory_csv(const std::filesystem::path& path, const std::vector<TrajectoryRow>& rows);

}  // namespace pendulum::experiment
