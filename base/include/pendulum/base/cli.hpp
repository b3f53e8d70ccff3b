#pragma once
// The command-line conventions of every program of the project, header-only (standard library and
// CLI11 templates only), so that even pendulum-sim, whose folder depends on nothing of ours, uses
// them. One exit-code convention (README, "Exit codes"):
//   0 ok, 1 runtime failure, 2 usage or configuration error, 130 interrupted (Ctrl-C, SIGTERM).
#include <algorithm>
#include <cstddef>
#include <cstdio>
#include <string>
#include <vector>

namespace pendulum::base {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;
inline constexpr int kExitInterrupted = 130;

namespace detail {
inline std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}
}  // namespace detail

// The candidate closest to `word` if it is a plausible typo of it (a few edits away), else "".
inline std::string nearest(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_distance = std::max<std::size_t>(2, word.size() / 3) + 1;
  for (const auto& c : candidates) {
    // A missing or extra suffix ("timeout" for "timeout_ms") counts as one edit.
    const bool affix = word.size() >= 3 && c.size() >= 3 && (c.rfind(word, 0) == 0 || word.rfind(c, 0) == 0);
    const std::size_t d = affix ? 1 : detail::edit_distance(word, c);
    if (d < best_distance) best_distance = d, best = c;
  }
  return best;
}

// A CLI11 parse error: --help / --version print and give 0. A first word that is no subcommand
// (and no positional argument could take it) gets only our message, with "did you mean", and 2:
// CLI11's own ("A subcommand is required", "The following argument was not expected") would come
// first and say less. Anything else prints CLI11's message and gives kExitUsage instead of
// CLI11's 1xx codes.
template <class App, class ParseError>
int exit_for_parse_error(App& app, const ParseError& e, int argc, char** argv) {
  if (e.get_exit_code() == 0) return app.exit(e) == 0 ? kExitOk : kExitUsage;  // --help
  std::vector<std::string> names;
  for (const auto* sub : app.get_subcommands([](const auto*) { return true; })) names.push_back(sub->get_name());
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  std::string program = argv[0];
  program = program.substr(program.find_last_of('/') + 1);
  const bool takes_positional = !app.get_options([](const auto* o) { return o->get_positional(); }).empty();
  if (!names.empty() && !takes_positional && argc > 1 && argv[1][0] != '-' &&
      std::find(names.begin(), names.end(), argv[1]) == names.end()) {
    const std::string guess = nearest(argv[1], names);
    std::fprintf(stderr, "%s: '%s' is not a subcommand (%s)%s\nRun with --help for more information.\n",
                 program.c_str(), argv[1], list.c_str(),
                 guess.empty() ? "" : ("; did you mean '" + guess + "'?").c_str());
    return kExitUsage;
  }
  // No subcommand given (CLI11: "A subcommand is required"): name them.
  if (!names.empty() && app.get_subcommands().empty() && app.get_require_subcommand_min() > 0) {
    std::fprintf(stderr, "%s: a subcommand is required (%s)\nRun with --help for more information.\n",
                 program.c_str(), list.c_str());
    return kExitUsage;
  }
  return app.exit(e) == 0 ? kExitOk : kExitUsage;
}

}  // namespace pendulum::base
