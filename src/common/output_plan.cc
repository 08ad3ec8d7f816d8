#include "common/output_plan.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "common/error.h"
#include "common/files.h"
#include "common/staged_dir.h"

namespace recoil::files {
namespace fs = std::filesystem;
namespace {

// Streams are written in place and hold no file to lose: /dev/stdout, /dev/null, a pipe.
bool is_stream(const std::string& path) {
  if (is_stdout(path)) return true;
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode) || S_ISSOCK(st.st_mode));
}

std::string named(const std::string& path, const std::string& role) { return in_quotes(path) + " (" + role + ")"; }

// Whether every entry of `dir` is one of recoil's: an output directory, a placed file it wrote,
// a JUnit file it wrote, or its own staging and temporary files.
bool holds_only_ours(const std::string& dir) {
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const fs::path& p = it->path();
    const std::string name = p.filename().string();
    if (name.starts_with(".recoil-")) continue;
    std::error_code e2;
    if (it->is_directory(e2) && !it->is_symlink(e2) && fs::exists(p / kMarker, e2)) continue;
    if (it->is_regular_file(e2) && written_by_recoil(p.string())) continue;
    return false;
  }
  return !ec;
}

void check_collection(const std::string& dir, const std::string& role) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(dir, ec);
  if (ec || st.type() == fs::file_type::not_found) return;
  if (st.type() == fs::file_type::symlink) {
    // A link to a directory is followed here: the collection is never replaced whole.
    if (!fs::is_directory(dir, ec))
      throw InputError("refusing to write into " + named(dir, role) + ": it is a link to something not a directory");
  } else if (st.type() != fs::file_type::directory) {
    throw InputError("refusing to write into " + named(dir, role) + ": it exists and is not a directory");
  }
  if (fs::exists(fs::path(dir) / kCollectionMarker, ec)) return;
  if ((fs::is_empty(dir, ec) && !ec) || holds_only_ours(dir)) return;
  throw InputError("refusing to write into " + named(dir, role) + ": it is a directory that recoil did not make (no " +
                   std::string(kCollectionMarker) +
                   " inside) and it holds files that are not recoil's; name a new or empty directory");
}

}  // namespace

OutputPlan& OutputPlan::add(Kind kind, const std::string& path, const std::string& role) {
  entries_.push_back({kind, path, role});
  return *this;
}

void OutputPlan::check() const {
  // The most specific rule first: stdout where a directory goes, a directory or page of the
  // user's, then the collection.
  for (const auto& e : entries_)
    if ((e.kind == Kind::Directory || e.kind == Kind::Collection) && e.path == "-")
      throw InputError("cannot write a directory to stdout: " + named(e.path, e.role) +
                       " names a directory here ('-' is stdout only where a file is written); name a directory");
  for (const auto& e : entries_) {
    if (e.kind == Kind::Input) note_input(e.path);
    if (e.kind == Kind::Directory) check_replaceable(e.path);
    if (e.kind == Kind::PlacedFile) {
      std::error_code ec;
      const auto st = fs::symlink_status(e.path, ec);
      if (!ec && st.type() != fs::file_type::not_found &&
          (st.type() != fs::file_type::regular || !written_by_recoil(e.path)))
        throw InputError("refusing to replace " + named(e.path, e.role) +
                         ": recoil did not write it (no recoil generator tag inside); move it away or name another "
                         "output directory");
    }
  }
  for (const auto& e : entries_)
    if (e.kind == Kind::Collection) check_collection(e.path, e.role);
  // No two outputs at one path, and none inside a directory another replaces whole.
  for (size_t i = 0; i < entries_.size(); ++i) {
    const auto& a = entries_[i];
    if (a.kind == Kind::File && is_stdout(a.path))
      for (size_t j = i + 1; j < entries_.size(); ++j)
        if (entries_[j].kind == Kind::File && is_stdout(entries_[j].path))
          throw InputError("two outputs of this run would go to stdout: " + named(a.path, a.role) + " and " +
                           named(entries_[j].path, entries_[j].role) + "; send one of them to a file");
    if (a.kind == Kind::Input || a.kind == Kind::Collection || is_stream(a.path)) continue;
    for (size_t j = i + 1; j < entries_.size(); ++j) {
      const auto& b = entries_[j];
      if (b.kind == Kind::Input || b.kind == Kind::Collection || is_stream(b.path)) continue;
      const bool same = identity(a.path) == identity(b.path);
      const bool nested = (a.kind == Kind::Directory && is_within(b.path, a.path)) ||
                          (b.kind == Kind::Directory && is_within(a.path, b.path));
      if (same || nested)
        throw InputError("two outputs of this run would " + std::string(same ? "share one path" : "overlap") + ": " +
                         named(a.path, a.role) + " and " + named(b.path, b.role) + "; give each its own path");
    }
  }
  // No output that replaces or holds an input (noted by the readers or declared here).
  for (const auto& e : entries_) {
    if (e.kind == Kind::Input || e.kind == Kind::Collection || is_stream(e.path)) continue;
    check_not_an_input(e.path, e.kind == Kind::Directory, e.role);
  }
}

void make_collection(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw OutputError("cannot create " + in_quotes(dir) + ": " + ec.message());
  const fs::path marker = fs::path(dir) / kCollectionMarker;
  if (fs::exists(marker, ec)) return;
  std::ofstream out(marker);
  out << "This directory holds outputs of recoil side by side; recoil replaces only what it wrote here.\n";
  if (!out.flush()) throw OutputError("cannot write " + in_quotes(marker.string()) + ": " + std::strerror(errno));
}

bool written_by_recoil(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string head(4096, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<size_t>(in.gcount()));
  return head.find("<meta name=\"generator\" content=\"recoil") != std::string::npos ||
         head.find("<testsuites name=\"recoil") != std::string::npos;
}

}  // namespace recoil::files
