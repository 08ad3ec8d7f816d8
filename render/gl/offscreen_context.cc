// The gl:: front: OffscreenContext forwards to a Renderer of the renderer module, which is
// loaded on first use by the shared module loader (common/module_loader.h).
#include "render/gl/offscreen_context.h"

#include <vector>

#include "common/error.h"
#include "common/module_loader.h"
#include "render/gl/renderer_module.h"

namespace recoil::gl {
namespace {

constexpr modules::ModuleSpec kRendererModule{
    .title = "renderer module",
    .file = RECOIL_RENDERER_FILE,
    .install_dir = RECOIL_RENDERER_INSTALL_DIR,
    .build_path = RECOIL_RENDERER_BUILD_PATH,
    .env = "RECOIL_RENDERER_MODULE",
    .entry = kModuleEntry,
    .version = kModuleVersion,
    .purpose = "needed to draw frames; is libosmesa6 installed?",
    .target = "recoil_renderer",
};

}  // namespace

std::vector<std::string> module_candidates() { return modules::candidates(kRendererModule); }

const ModuleApi& module_api() { return modules::api<ModuleApi>(kRendererModule); }

std::unique_ptr<GlBackend> make_osmesa_backend() { return module_api().make_osmesa_backend(); }

OffscreenContext::OffscreenContext() : OffscreenContext(make_osmesa_backend()) {}

OffscreenContext::OffscreenContext(std::unique_ptr<GlBackend> backend) {
  if (!backend) throw OutputError("render: no GL backend given");
  impl_ = module_api().make_renderer(std::move(backend));
}

OffscreenContext::~OffscreenContext() = default;

image::Image OffscreenContext::render(const scene::Scene& scene, int width, int height) {
  image::Image out;
  impl_->render(scene, width, height, out, Antialias::Coverage);
  return out;
}

void OffscreenContext::render(const scene::Scene& scene, int width, int height, image::Image& out,
                              Antialias antialias) {
  impl_->render(scene, width, height, out, antialias);
}

std::string OffscreenContext::renderer() const { return impl_->renderer(); }

int OffscreenContext::samples() const { return impl_->samples(); }

}  // namespace recoil::gl
