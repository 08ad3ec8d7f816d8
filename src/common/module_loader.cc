#include "common/module_loader.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <utility>

#include "common/error.h"

namespace recoil::modules {
namespace {

std::string executable_dir() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : exe.parent_path().string();
}

// Opens the first candidate that loads and exports a table of the spec's version; throws with
// every candidate's reason otherwise.
const void* open_module(const ModuleSpec& spec) {
  std::string reasons;
  for (const std::string& path : candidates(spec)) {
    if (!std::filesystem::exists(path)) {
      reasons += "\n  " + path + ": no such file";
      continue;
    }
    // RTLD_LOCAL: the module's symbols (only its entry is exported anyway) stay its own. Open
    // MPI's plugins resolve against libmpi through their own dependencies (Debian 12), so the MPI
    // module needs no RTLD_GLOBAL either (mpirun -np 2 tested).
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* why = dlerror();
      reasons += "\n  " + path + ": " + (why ? why : "dlopen failed");
      continue;
    }
    using Entry = const void* (*)();
    auto entry = reinterpret_cast<Entry>(dlsym(handle, spec.entry));
    const void* table = entry ? entry() : nullptr;
    if (!table) {
      reasons += "\n  " + path + ": no " + spec.entry + " (not a recoil " + spec.title + ")";
      dlclose(handle);
      continue;
    }
    // The table is standard-layout with `int version` first, so it is readable through an int*.
    if (const int version = *static_cast<const int*>(table); version != spec.version) {
      reasons += "\n  " + path + ": module version " + std::to_string(version) + ", this program needs " +
                 std::to_string(spec.version) + " (a stale build?)";
      dlclose(handle);
      continue;
    }
    return table;  // kept loaded until exit: its objects may outlive any scope here
  }
  throw OutputError("cannot load the " + std::string(spec.title) + " (" + spec.purpose + "); tried:" + reasons +
                    "\n  set " + spec.env + " to its path or rebuild the '" + spec.target + "' target");
}

}  // namespace

std::vector<std::string> candidates(const ModuleSpec& spec) {
  if (const char* env = std::getenv(spec.env); env && *env) return {env};  // exclusive
  std::vector<std::string> out;
  const std::string dir = executable_dir();
  if (!dir.empty()) {
    out.push_back(dir + "/" + spec.file);
    out.push_back(dir + "/../" + spec.install_dir + "/" + spec.file);
  }
  out.emplace_back(spec.build_path);
  return out;
}

const void* load(const ModuleSpec& spec) {
  static std::mutex mutex;
  static std::vector<std::pair<std::string, const void*>> loaded;  // by entry name
  std::lock_guard lock(mutex);
  for (const auto& [entry, table] : loaded)
    if (entry == spec.entry) return table;
  const void* table = open_module(spec);
  loaded.emplace_back(spec.entry, table);
  return table;
}

}  // namespace recoil::modules
