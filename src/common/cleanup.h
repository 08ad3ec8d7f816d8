// What a run leaves behind if it is stopped, and the points where the fault tests stop it.
//
// A run's staging directories and named temporary files are registered here while they exist.
// The signal handlers of install_signal_cleanup() (SIGINT, SIGTERM, SIGHUP; the CLI installs
// them, the Python module does not) remove every registered path with system calls that are
// safe in a handler, then let the signal end the process as it would have. A run killed with
// SIGKILL leaves them; the next run into the same directory finds them by their lock
// (staged_dir.h) and removes them.
//
// fault_point() is the hook of the fault tests (tests/faults): with RECOIL_FAULT=<signal>@<n>
// in the environment the n-th fault point of the process sends it <signal> (KILL, INT, TERM,
// HUP); with RECOIL_FAULT=pause@<n>:<file> the n-th point creates <file>.paused and waits until
// <file> exists. RECOIL_FAULT_COUNT=<file> writes the number of points reached to <file> at
// exit. Points sit where outputs are written and where long work reports progress, so a test
// reaches "killed while writing the 3rd file" by its number, not by a timing window.
#pragma once
#include <string>

namespace recoil::files {

/// A registered path; removed from the registry when destroyed (the path itself is not touched).
class CleanupEntry {
 public:
  CleanupEntry() = default;
  /// Registers `path` (a directory or file, removed whole) and `lock` (a file, removed after it;
  /// may be empty). Paths are made absolute. At most 64 entries at once; more are not
  /// registered (they are still found by the next run).
  CleanupEntry(const std::string& path, const std::string& lock);
  ~CleanupEntry();
  CleanupEntry(CleanupEntry&& other) noexcept;
  CleanupEntry& operator=(CleanupEntry&& other) noexcept;
  CleanupEntry(const CleanupEntry&) = delete;
  CleanupEntry& operator=(const CleanupEntry&) = delete;

 private:
  int slot_ = -1;
};

/// Installs the handlers of SIGINT, SIGTERM and SIGHUP (a signal the caller ignores stays
/// ignored). Call once, before any thread starts.
void install_signal_cleanup();

/// A point where the fault tests may stop the run (see above); nothing without RECOIL_FAULT.
void fault_point();

}  // namespace recoil::files
