// File output with the guarantees of docs/interface.md ("Outputs"): a file appears whole or not
// at all, the earlier version of an output survives any failure of the run, and nothing the
// run reads is replaced by it.
#pragma once
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace recoil::files {

/// A path as the error messages quote it: 'path'.
std::string in_quotes(const std::string& path);
/// The directory `path` is in ("." for a bare name).
std::string parent_dir(const std::string& path);

/// The files of one run, published together: add() writes each one's content now (into an
/// unnamed temporary file beside it, so a full disk fails here and replaces nothing), commit()
/// then writes the streams and puts every file in place with one rename each. Destroyed without
/// commit(), it leaves every earlier file as it was. For each path:
/// - a regular file (or none) is replaced, keeping an existing file's permissions;
/// - a symbolic link is followed: its target is replaced, the link stays;
/// - a character device or FIFO (/dev/stdout, /dev/null, a pipe) is written in place, at commit;
///   "-" and any path to the process's stdout (is_stdout) write to stdout;
/// - a directory or block device is refused.
/// Throws OutputError naming the path and the reason; InputError when the path is an input of
/// this run (note_input).
class OutputFiles {
 public:
  OutputFiles();
  ~OutputFiles();
  OutputFiles(const OutputFiles&) = delete;
  OutputFiles& operator=(const OutputFiles&) = delete;

  void add(const std::string& path, std::string_view content);
  void commit();

 private:
  struct Pending;
  std::vector<std::unique_ptr<Pending>> pending_;
};

/// Whether an output `path` is this process's standard output: "-" (which names stdout wherever
/// a file is written), or a path to the same stream (/dev/stdout, /proc/self/fd/1 on a pipe, a
/// terminal or a socket). A regular file stdout is redirected to is not: it is written like any
/// file (replaced whole), so `-o out.csv >out.csv` cannot truncate it mid-run.
bool is_stdout(const std::string& path);

/// One file, whole or not at all: OutputFiles with one file.
void write_atomic(const std::string& path, const std::string& content);

/// Reads a whole regular file. Throws InputError "cannot read <what> '<path>': <reason>".
std::string read_all(const std::string& path, const std::string& what);

/// Notes a file or directory this run reads (every reader of input files calls it): no output
/// of the run may replace it, and no output directory replaced whole may contain it.
void note_input(const std::string& path);
/// Throws InputError when writing `output` (a file, or with `whole_directory` a directory that
/// is replaced whole) would replace or delete an input noted so far. `role` names the output in
/// the message ("-o").
void check_not_an_input(const std::string& output, bool whole_directory, const std::string& role);
/// The path as the output rules compare paths: absolute, symbolic links of its existing part
/// resolved, "." and ".." removed.
std::string identity(const std::string& path);
/// Whether `path` is `dir` or inside it (both identities).
bool is_within(const std::string& path, const std::string& dir);

/// Removes what killed or stopped runs left in `dir`: staging directories and temporary files
/// whose lock no process holds (staged_dir.h), and directories being discarded. Never touches
/// a live run's files or anything not named like ours.
void remove_leftovers(const std::string& dir);

/// Removes a directory of ours whole: a staging directory is renamed to a trash name first, so
/// that a removal stopped half way leaves nothing that looks live.
void discard_directory(const std::string& dir);

/// A file created under the name `dir/<prefix><id><suffix>` (id unique), already locked by this
/// process (flock, held until fd is closed), so that remove_leftovers() in any process on any
/// host of a shared file system sees it as live from the moment it has that name.
struct LockedFile {
  int fd = -1;
  std::string id, path;
};
LockedFile create_locked_file(const std::string& dir, std::string_view prefix, std::string_view suffix);

/// Why `name` cannot name an output directory or file, or nullopt when it can: 1 to 64
/// characters of A-Z a-z 0-9 . _ -, starting with a letter or digit (so no "..", "/", hidden or
/// option-like names).
std::optional<std::string> output_name_problem(std::string_view name);

}  // namespace recoil::files
