#pragma once
// A recording: what pendulum-lli reported, period by period, in a CSV file (sysid/README.md).
// The same format for the identification experiments and for a plain telemetry recording.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "pendulum/env/lli_client.hpp"

namespace pendulum::sysid {

// A recording that cannot be used, naming the file and the experiment.
class RecordingError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The flag columns of a row (pendulum.v1.StatusFlags as recorded; lease_held is not).
struct RecordedFlags {
  bool limit_reached = false, watchdog_fired = false, fault_latched = false;
  bool clipped_command = false, resetting = false;
};

struct Sample {
  int segment = 0;              // counts resets: the plant restarts at each segment's first row
  std::uint64_t sequence = 0;   // the daemon's control period
  std::uint64_t timestamp_ns = 0;
  std::uint64_t gap = 0;        // periods missing before this row (overruns, dropped telemetry)
  sim::State state{};
  double applied_voltage = 0.0; // as the daemon reported it (meaning depends on the mode)
  RecordedFlags flags{};
};

struct Recording {
  std::string experiment;       // "swing" | "cart_steps" | "telemetry"
  std::filesystem::path file;   // where it was read from (for messages)
  std::string backend;          // "twin" | "rig"
  bool lockstep = true;
  double dt = 0.05;
  double max_voltage = 12.0;
  double soft_limit = 0.0;
  double action_delay_s = 0.0;           // the twin's, from its Info; the rig's is not known
  std::optional<sim::Parameters> model;  // the twin's model, from its Info (the truth on a twin)
  std::map<std::string, std::string> notes;  // other header lines
  std::vector<Sample> samples;
};

// Writes the header and one row per observation, flushed at once (a crash loses nothing).
class RecordingWriter {
 public:
  RecordingWriter(const std::filesystem::path& file, const std::string& experiment,
                  const v1::Info& info, const std::map<std::string, std::string>& notes = {});
  // `segment` is a new start (after a reset); gaps are found from the sequence.
  void write(const v1::Observation& o, int segment);
  std::size_t rows() const { return rows_; }

 private:
  std::ofstream out_;
  std::filesystem::path file_;
  std::optional<std::uint64_t> last_sequence_;
  int last_segment_ = -1;
  std::size_t rows_ = 0;
};

Recording read_recording(const std::filesystem::path& file);  // throws RecordingError

// The voltage the plant held over the interval after row i, until row i+1 (the daemon reports
// it at the end of that interval in lockstep, at its start in real time).
std::vector<double> voltage_after_rows(const Recording& r);

}  // namespace pendulum::sysid
