#pragma once
// What a run folder, a log and --version record about the program that made them: the project's
// version and the commit of its source tree, e.g. "0.1.0+d18d33e0b1c2" or, for a tree with
// uncommitted changes, "0.1.0+d18d33e0b1c2-dirty". Filled in at every build (cmake/version.cmake),
// so it cannot go stale as a configure-time value would.
namespace pendulum::base {
const char* build_version();  // "<version>+<commit>"
const char* build_commit();   // git describe --always --dirty, or "unknown"
}  // namespace pendulum::base
