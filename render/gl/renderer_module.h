// The interface between the gl:: front (linked into every program) and the renderer module
// (librecoil_renderer.so: OSMesa, LLVM, the text painter), which the front loads with dlopen on
// the first OffscreenContext. Programs that draw nothing never map OSMesa or LLVM.
//
// Both sides are built from this tree with the same compiler, so the interface is C++
// (virtual calls, std::string, exceptions); kModuleVersion catches a stale module.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "render/gl/offscreen_context.h"
#include "render/image/image.h"
#include "render/scene/scene.h"

namespace recoil::gl {

/// One GL context with its render targets (the module's side of an OffscreenContext).
/// Every method may throw recoil::OutputError.
class Renderer {
 public:
  virtual ~Renderer() = default;
  virtual void render(const scene::Scene& scene, int width, int height, image::Image& out, Antialias antialias) = 0;
  virtual std::string renderer() const = 0;
  virtual int samples() const = 0;
};

/// Bumped whenever Renderer, GlBackend or ModuleApi change.
constexpr int kModuleVersion = 2;

/// What the module exports (one symbol, kModuleEntry, returning a pointer to this).
struct ModuleApi {
  int version;
  /// The OSMesa backend (throws OutputError when no context can be created).
  std::unique_ptr<GlBackend> (*make_osmesa_backend)();
  /// A renderer on `backend` (takes ownership); checks the context's limits and the HUD font.
  std::unique_ptr<Renderer> (*make_renderer)(std::unique_ptr<GlBackend> backend);
};

/// The name of the module's entry point: extern "C" const ModuleApi* recoil_renderer_module();
constexpr const char* kModuleEntry = "recoil_renderer_module";

/// The module's API, loaded on first use (thread-safe). Throws recoil::OutputError naming every
/// place looked at and why each failed.
const ModuleApi& module_api();

/// Where module_api() looks, in order: beside the executable (the build tree), the installed
/// module (<exe>/../lib/recoil/), the build tree's module; only $RECOIL_RENDERER_MODULE when set.
std::vector<std::string> module_candidates();

}  // namespace recoil::gl
