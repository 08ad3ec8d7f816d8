// File output with the guarantees of INTERFACE.md: a file appears whole or not at all.
#pragma once
#include <string>

namespace recoil::files {

/// Writes `content` to `path` through a temporary file in the same directory and a rename,
/// so a reader never sees a half-written file. Throws OutputError naming the path.
void write_atomic(const std::string& path, const std::string& content);

/// Reads a whole file. Throws InputError "cannot read <what> '<path>': <reason>".
std::string read_all(const std::string& path, const std::string& what);

}  // namespace recoil::files
