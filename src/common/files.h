// File output with the guarantees of docs/interface.md: a file appears whole or not at all.
#pragma once
#include <optional>
#include <string>
#include <string_view>

namespace recoil::files {

/// Writes `content` to `path` so that a reader never sees a half-written file and nothing but
/// `path` itself changes:
/// - a regular file (or none) is replaced through a temporary file beside it and one rename,
///   keeping an existing file's permissions; a failed write (a full disk) leaves it untouched;
/// - a symbolic link is followed: its target is replaced, the link stays;
/// - a character device or FIFO (/dev/stdout, /dev/null, a pipe) is written in place;
/// - a directory or block device is refused.
/// Throws OutputError naming the path and the reason.
/// A path as the error messages quote it: 'path'.
std::string in_quotes(const std::string& path);

void write_atomic(const std::string& path, const std::string& content);

/// Reads a whole regular file. Throws InputError "cannot read <what> '<path>': <reason>".
std::string read_all(const std::string& path, const std::string& what);

/// Why `name` cannot name an output directory or file, or nullopt when it can: 1 to 64
/// characters of A-Z a-z 0-9 . _ -, starting with a letter or digit (so no "..", "/", hidden or
/// option-like names).
std::optional<std::string> output_name_problem(std::string_view name);

}  // namespace recoil::files
