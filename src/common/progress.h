// Progress of a long command on stderr (report, compare, sweep, calibrate, diagnose), the same
// way everywhere: on a terminal one line rewritten in place; otherwise (a CI log, a file) plain
// lines, at most one every `interval_s` seconds; always a final line naming what was written;
// nothing at all with --quiet. Thread-safe.
#pragma once
#include <chrono>
#include <cstddef>
#include <cstdio>
#include <mutex>
#include <string>

namespace recoil {

class Progress {
 public:
  /// `command` prefixes every line ("recoil: sweep: ..."). `stream` is stderr unless a test
  /// passes another; `terminal` is then whether it counts as one.
  Progress(std::string command, bool quiet, double interval_s = 3.0);
  Progress(std::string command, bool quiet, double interval_s, std::FILE* stream, bool terminal);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  /// A stage or state ("heavy: simulating"); shown unless the last line is younger than the
  /// interval (off a terminal).
  void update(const std::string& what);
  /// "done/total what" ("12/40 points").
  void update(std::size_t done, std::size_t total, const std::string& what);
  /// A line that is always shown (unless quiet), e.g. one finished report.
  void line(const std::string& what);
  /// The final line: "wrote <what> (<seconds> s)".
  void finish(const std::string& written);

  bool quiet() const { return quiet_; }

 private:
  void emit(const std::string& text, bool force);
  std::string command_;
  bool quiet_;
  double interval_s_;
  std::FILE* stream_;
  bool terminal_;
  bool open_line_ = false;  ///< a terminal line waiting to be rewritten or ended
  bool shown_any_ = false;
  std::chrono::steady_clock::time_point start_, last_;
  std::mutex mutex_;
};

}  // namespace recoil
