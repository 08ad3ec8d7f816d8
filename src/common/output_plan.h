// The output rules of one run, checked in one place before any work starts (docs/interface.md,
// "Outputs"): nothing the user made is replaced or deleted, no two outputs share a path, and no
// output replaces or holds an input of the run.
//
// A command declares what it will read and write, then calls check():
// - file(): a file the user named (-o F, --summary F, --junit F): replaced, whole or not at all;
// - directory(): a directory replaced whole (-o DIR of calibrate, diagnose, ...): absent, empty,
//   or carrying recoil's marker (staged_dir.h);
// - collection() and placed_file(): a directory that holds several outputs of recoil beside
//   each other (report -o DIR: DIR/<name>/ and DIR/index.html); it must be absent, empty, marked
//   as a collection (kCollectionMarker), or hold nothing but recoil's outputs; a placed file is
//   replaced only when recoil wrote it (its generator signature);
// - input(): what the run reads besides the files its readers note (note_input), e.g. the
//   shard directories of merge.
#pragma once
#include <string>
#include <vector>

namespace recoil::files {

/// The marker of a directory that holds recoil's outputs side by side (report -o DIR).
inline constexpr const char* kCollectionMarker = ".recoil-collection";

class OutputPlan {
 public:
  OutputPlan& input(const std::string& path, const std::string& role) { return add(Kind::Input, path, role); }
  OutputPlan& file(const std::string& path, const std::string& role) { return add(Kind::File, path, role); }
  OutputPlan& directory(const std::string& path, const std::string& role) { return add(Kind::Directory, path, role); }
  OutputPlan& collection(const std::string& path, const std::string& role) { return add(Kind::Collection, path, role); }
  OutputPlan& placed_file(const std::string& path, const std::string& role) {
    return add(Kind::PlacedFile, path, role);
  }
  /// Throws InputError (exit 2) naming the paths, their roles and the rule.
  void check() const;

 private:
  enum class Kind { Input, File, Directory, Collection, PlacedFile };
  OutputPlan& add(Kind kind, const std::string& path, const std::string& role);
  struct Entry {
    Kind kind;
    std::string path, role;
  };
  std::vector<Entry> entries_;
};

/// Creates `dir` (and its parents) as a collection: the marker inside. Throws OutputError.
void make_collection(const std::string& dir);

/// Whether `path` is a file recoil wrote as a placed file (an HTML page with recoil's generator
/// tag).
bool written_by_recoil(const std::string& path);

}  // namespace recoil::files
