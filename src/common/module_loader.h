// Run-time modules: the parts of the program that map heavy libraries (the GL renderer: OSMesa
// and LLVM; the plot module: Cairo, Pango, fontconfig; the MPI module: Open MPI) are shared
// objects built by this tree and loaded with dlopen on first use, so a command that needs none
// of them starts without mapping any (docs/architecture.md, "Run-time modules").
//
// A module exports one extern "C" function returning a pointer to its API table: a
// standard-layout struct of function pointers whose first member is `int version`. Both sides
// are built from this tree with the same compiler, so the tables may use C++ types and the
// functions may throw recoil::OutputError and friends; the version catches a stale module.
#pragma once
#include <string>
#include <vector>

namespace recoil::modules {

/// One module: where it is looked for and what it must export. Specs are constants of the
/// program (one per module), compared by their entry name.
struct ModuleSpec {
  const char* title;        ///< for messages: "renderer module"
  const char* file;         ///< file name: "librecoil_renderer.so"
  const char* install_dir;  ///< below the installation prefix: "lib/recoil"
  const char* build_path;   ///< the module in the build tree (absolute)
  const char* env;          ///< the override; when set it is the only place looked at
  const char* entry;        ///< the exported function returning the API table
  int version;              ///< the version the API table must carry
  const char* purpose;      ///< for the failure message: "needed to draw frames; is libosmesa6 installed?"
  const char* target;       ///< the CMake target that builds it: "recoil_renderer"
};

/// Where the module is looked for, in order: only $env when it is set and not empty; else
/// beside the executable (the build tree), <exe>/../<install_dir>/ (an installation), then
/// build_path (programs elsewhere in the build tree: tests, the Python module).
std::vector<std::string> candidates(const ModuleSpec& spec);

/// The module's API table, loaded on the first call (thread-safe; later calls return the same
/// pointer; the module stays loaded until exit). Throws recoil::OutputError naming every place
/// looked at and why each failed (a failure is not cached: every caller gets the error).
const void* load(const ModuleSpec& spec);

/// load(), typed: `Api` is the module's table (first member `int version`).
template <class Api>
const Api& api(const ModuleSpec& spec) {
  return *static_cast<const Api*>(load(spec));
}

}  // namespace recoil::modules
