#include "common/progress.h"

#include "common/cleanup.h"

#include <unistd.h>

namespace recoil {

Progress::Progress(std::string command, bool quiet, double interval_s)
    : Progress(std::move(command), quiet, interval_s, stderr, ::isatty(STDERR_FILENO) != 0) {}

Progress::Progress(std::string command, bool quiet, double interval_s, std::FILE* stream, bool terminal)
    : command_(std::move(command)),
      quiet_(quiet),
      interval_s_(interval_s),
      stream_(stream),
      terminal_(terminal),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

Progress::~Progress() {
  std::lock_guard lock(mutex_);
  if (open_line_) std::fputc('\n', stream_);
}

void Progress::emit(const std::string& text, bool force) {
  if (quiet_) return;
  std::lock_guard lock(mutex_);
  const auto now = std::chrono::steady_clock::now();
  if (!terminal_ && !force && shown_any_ && std::chrono::duration<double>(now - last_).count() < interval_s_) return;
  const std::string s = "recoil: " + command_ + ": " + text;
  if (terminal_ && !force) {
    std::fprintf(stream_, "\r%s\033[K", s.c_str());
    open_line_ = true;
  } else {
    std::fprintf(stream_, "%s%s\n", open_line_ ? "\r\033[K" : "", s.c_str());
    open_line_ = false;
  }
  std::fflush(stream_);
  shown_any_ = true;
  last_ = now;
}

void Progress::update(const std::string& what) {
  files::fault_point();  // long work reports progress: where the fault tests stop a run
  emit(what, false);
}

void Progress::update(std::size_t done, std::size_t total, const std::string& what) {
  files::fault_point();
  emit(std::to_string(done) + "/" + std::to_string(total) + " " + what, false);
}

void Progress::line(const std::string& what) { emit(what, true); }

void Progress::finish(const std::string& written) {
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  char buf[32];
  std::snprintf(buf, sizeof buf, " (%.1f s)", s);
  emit("wrote " + written + buf, true);
}

}  // namespace recoil
