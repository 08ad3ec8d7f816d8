// The gl:: front: OffscreenContext forwards to a Renderer of the renderer module, which is
// loaded here with dlopen on first use.
#include "render/gl/offscreen_context.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <vector>

#include "common/error.h"
#include "render/gl/renderer_module.h"

namespace recoil::gl {
namespace {

std::string executable_dir() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : exe.parent_path().string();
}

// Loads the first candidate that opens and exports a module of our version; throws with
// every reason otherwise.
const ModuleApi* load_module() {
  std::string reasons;
  for (const std::string& path : module_candidates()) {
    if (!std::filesystem::exists(path)) {
      reasons += "\n  " + path + ": no such file";
      continue;
    }
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* why = dlerror();
      reasons += "\n  " + path + ": " + (why ? why : "dlopen failed");
      continue;
    }
    using Entry = const ModuleApi* (*)();
    auto entry = reinterpret_cast<Entry>(dlsym(handle, kModuleEntry));
    const ModuleApi* api = entry ? entry() : nullptr;
    if (!api) {
      reasons += "\n  " + path + ": no " + kModuleEntry + " (not a recoil renderer module)";
      dlclose(handle);
      continue;
    }
    if (api->version != kModuleVersion) {
      reasons += "\n  " + path + ": module version " + std::to_string(api->version) + ", this program needs " +
                 std::to_string(kModuleVersion) + " (a stale build?)";
      dlclose(handle);
      continue;
    }
    return api;  // kept loaded until exit: its objects may outlive any scope here
  }
  throw OutputError("cannot load the renderer module (needed to draw frames; is libosmesa6 installed?); tried:" +
                    reasons + "\n  set RECOIL_RENDERER_MODULE to its path or rebuild the 'recoil_renderer' target");
}

}  // namespace

std::vector<std::string> module_candidates() {
  std::vector<std::string> out;
  if (const char* env = std::getenv("RECOIL_RENDERER_MODULE"); env && *env) return {env};  // exclusive
  const std::string dir = executable_dir();
  if (!dir.empty()) {
    out.push_back(dir + "/" RECOIL_RENDERER_FILE);
    out.push_back(dir + "/../" RECOIL_RENDERER_INSTALL_DIR "/" RECOIL_RENDERER_FILE);
  }
  out.emplace_back(RECOIL_RENDERER_BUILD_PATH);
  return out;
}

const ModuleApi& module_api() {
  // A failed load is not cached: the error is reported to every caller.
  static std::mutex mutex;
  static const ModuleApi* api = nullptr;
  std::lock_guard lock(mutex);
  if (!api) api = load_module();
  return *api;
}

std::unique_ptr<GlBackend> make_osmesa_backend() { return module_api().make_osmesa_backend(); }

OffscreenContext::OffscreenContext() : OffscreenContext(make_osmesa_backend()) {}

OffscreenContext::OffscreenContext(std::unique_ptr<GlBackend> backend) {
  if (!backend) throw OutputError("render: no GL backend given");
  impl_ = module_api().make_renderer(std::move(backend));
}

OffscreenContext::~OffscreenContext() = default;

image::Image OffscreenContext::render(const scene::Scene& scene, int width, int height) {
  image::Image out;
  impl_->render(scene, width, height, out);
  return out;
}

void OffscreenContext::render(const scene::Scene& scene, int width, int height, image::Image& out) {
  impl_->render(scene, width, height, out);
}

std::string OffscreenContext::renderer() const { return impl_->renderer(); }

int OffscreenContext::samples() const { return impl_->samples(); }

}  // namespace recoil::gl
