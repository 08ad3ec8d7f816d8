#include "common/cleanup.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

namespace recoil::files {
namespace {

// Fixed slots, written by the registering thread and read by a signal handler: a slot's text
// is complete before its state says so (release/acquire), and nothing is allocated in the
// handler.
constexpr int kSlots = 64;
constexpr size_t kPathMax = 4096;
enum State : int { kFree = 0, kFilling = 1, kReady = 2 };
struct Slot {
  std::atomic<int> state{kFree};
  std::array<char, kPathMax> path{};   ///< removed whole
  std::array<char, kPathMax> trash{};  ///< where `path` is renamed first (empty: removed in place)
  std::array<char, kPathMax> lock{};   ///< removed after `path` (empty: none)
};
Slot g_slots[kSlots];

bool copy_into(std::array<char, kPathMax>& dst, const std::string& s) {
  if (s.size() + 1 > dst.size()) return false;
  std::memcpy(dst.data(), s.c_str(), s.size() + 1);
  return true;
}

// Removes `name` under `dirfd` (a file, or a directory with everything in it) with system
// calls only: safe in a signal handler. Depth-bounded (our directories are at most 3 deep).
void remove_tree_at(int dirfd, const char* name, int depth) {
  if (::unlinkat(dirfd, name, 0) == 0 || errno == ENOENT) return;
  if (depth > 6) return;
  for (int pass = 0; pass < 4; ++pass) {
    const int fd = ::openat(dirfd, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
    if (fd < 0) return;
    alignas(8) char buf[4096];
    for (;;) {
      const long n = ::syscall(SYS_getdents64, fd, buf, sizeof buf);
      if (n <= 0) break;
      for (long off = 0; off < n;) {
        struct Dirent64 {
          ino64_t d_ino;
          off64_t d_off;
          unsigned short d_reclen;
          unsigned char d_type;
          char d_name[1];
        };
        const auto* d = reinterpret_cast<const Dirent64*>(buf + off);
        off += d->d_reclen;
        if (std::strcmp(d->d_name, ".") == 0 || std::strcmp(d->d_name, "..") == 0) continue;
        remove_tree_at(fd, d->d_name, depth + 1);
      }
    }
    ::close(fd);
    if (::unlinkat(dirfd, name, AT_REMOVEDIR) == 0 || errno == ENOENT) return;
    // ENOTEMPTY: another thread wrote into it meanwhile; another pass.
  }
}

void remove_registered() {
  for (auto& s : g_slots) {
    if (s.state.load(std::memory_order_acquire) != kReady) continue;
    const char* victim = s.path.data();
    if (s.trash[0] != '\0' && ::rename(s.path.data(), s.trash.data()) == 0) victim = s.trash.data();
    remove_tree_at(AT_FDCWD, victim, 0);
    if (s.lock[0] != '\0') ::unlink(s.lock.data());
  }
}

void on_signal(int sig) {
  const int saved = errno;
  remove_registered();
  errno = saved;
  // SA_RESETHAND restored the default action: the signal now ends the process as it would have.
  ::raise(sig);
  // Still here: PID 1 of a PID namespace (a container) ignores signals of default action. The
  // run is over all the same (kubectl delete sends SIGTERM), with the shell's code for it.
  ::_exit(128 + sig);
}

// RECOIL_FAULT, parsed once.
struct FaultPlan {
  int signal = 0;  ///< 0: none; -1: pause
  long at = 0;
  std::string file;  ///< pause: the file to wait for
  std::string count_file;
  std::atomic<long> reached{0};
};

FaultPlan& fault_plan() {
  static FaultPlan* plan = [] {
    auto* p = new FaultPlan;  // never destroyed: fault points may run during exit
    if (const char* f = std::getenv("RECOIL_FAULT")) {
      const std::string spec = f;
      const auto at = spec.find('@');
      if (at != std::string::npos) {
        const std::string what = spec.substr(0, at);
        std::string rest = spec.substr(at + 1);
        if (what == "pause") {
          const auto colon = rest.find(':');
          if (colon != std::string::npos) {
            p->file = rest.substr(colon + 1);
            rest = rest.substr(0, colon);
            p->signal = -1;
          }
        } else if (what == "KILL") {
          p->signal = SIGKILL;
        } else if (what == "INT") {
          p->signal = SIGINT;
        } else if (what == "TERM") {
          p->signal = SIGTERM;
        } else if (what == "HUP") {
          p->signal = SIGHUP;
        }
        p->at = std::atol(rest.c_str());
      }
    }
    if (const char* c = std::getenv("RECOIL_FAULT_COUNT")) {
      p->count_file = c;
      std::atexit([] { std::ofstream(fault_plan().count_file) << fault_plan().reached.load() << "\n"; });
    }
    return p;
  }();
  return *plan;
}

}  // namespace

CleanupEntry::CleanupEntry(const std::string& path, const std::string& lock) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path abs = fs::absolute(path, ec);
  if (ec) return;
  std::string trash;
  const std::string name = abs.filename().string();
  if (name.starts_with(".recoil-stage-"))
    trash = (abs.parent_path() / (".recoil-trash-" + name.substr(std::strlen(".recoil-stage-")))).string();
  const std::string lock_abs = lock.empty() ? std::string() : fs::absolute(lock, ec).string();
  for (int i = 0; i < kSlots; ++i) {
    int expected = kFree;
    if (!g_slots[i].state.compare_exchange_strong(expected, kFilling, std::memory_order_acq_rel)) continue;
    Slot& s = g_slots[i];
    if (!copy_into(s.path, abs.string()) || !copy_into(s.trash, trash) || !copy_into(s.lock, lock_abs)) {
      s.state.store(kFree, std::memory_order_release);
      return;
    }
    s.state.store(kReady, std::memory_order_release);
    slot_ = i;
    return;
  }
}

CleanupEntry::~CleanupEntry() {
  if (slot_ >= 0) g_slots[slot_].state.store(kFree, std::memory_order_release);
}

CleanupEntry::CleanupEntry(CleanupEntry&& other) noexcept : slot_(other.slot_) { other.slot_ = -1; }

CleanupEntry& CleanupEntry::operator=(CleanupEntry&& other) noexcept {
  if (this != &other) {
    if (slot_ >= 0) g_slots[slot_].state.store(kFree, std::memory_order_release);
    slot_ = other.slot_;
    other.slot_ = -1;
  }
  return *this;
}

void install_signal_cleanup() {
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;  // nohup, a batch system
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND;  // a second signal while cleaning ends the process at once
    ::sigaction(sig, &sa, nullptr);
  }
}

void fault_point() {
  FaultPlan& p = fault_plan();
  const long n = ++p.reached;
  if (p.signal == 0 || n != p.at) return;
  if (p.signal > 0) {
    ::raise(p.signal);  // delivered before raise returns: the handler (or the kernel) ends the run here
    return;
  }
  std::ofstream(p.file + ".paused") << ::getpid() << "\n";
  while (!std::filesystem::exists(p.file)) std::this_thread::sleep_for(std::chrono::milliseconds(20));
}

}  // namespace recoil::files
