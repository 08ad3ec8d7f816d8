// The animation frames (issue 30; the goal: 120 frames at 1280x720 in <= 0.8 s on 2 cores):
// - BM_Frames: write_frames as the report calls it, 120 palette PNGs of the synthetic P-64
//   cycle (render/gl/demo_cycle.h) on every core, wall time; counter frame_bytes (mean file);
// - BM_RenderFrame: one 1280x720 frame drawn and read back, by antialiasing: 0 analytic
//   coverage (the frames), 1 2x2 supersampling (the frames before), 2 4x4 (the reference of
//   tests/render), 3 none;
// - BM_EncodeFrame: one frame to a palette PNG: 0 as the frames are (the animation's palette,
//   UP rows, Z_RLE), 1 as they were (a palette cut per frame, no filter, zlib level 6).
// The first draw of a context pays the LLVM JIT and is left out of the per-frame figures; CPU
// times are the whole process's (llvmpipe rasterises on threads of its own).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "render/gl/demo_cycle.h"
#include "render/gl/frames.h"
#include "render/gl/offscreen_context.h"
#include "render/image/image.h"

namespace {

using namespace recoil;

std::string temp_dir() {
  return (std::filesystem::temp_directory_path() / ("recoil_frames_bench_" + std::to_string(::getpid()))).string();
}

gl::OffscreenContext& context() {
  static gl::OffscreenContext* c = new gl::OffscreenContext();  // one for the process
  return *c;
}

scene::Scene frame_scene(const std::vector<scene::Pose>& poses, size_t i) {
  const std::vector<scene::Pose> history(poses.begin(), poses.begin() + static_cast<std::ptrdiff_t>(i));
  return scene::build_scene(gl::demo::p64_geometry(), poses[i], poses.front(), history, scene::FrameOptions{});
}

void BM_Frames(benchmark::State& state) {
  const std::vector<scene::Pose> poses = gl::demo::firing_cycle(static_cast<int>(state.range(0)));
  const std::string dir = temp_dir();
  gl::write_frames(context(), gl::demo::p64_geometry(), poses, scene::FrameOptions{}, dir);  // JIT, directory
  std::vector<std::string> paths;
  for (auto _ : state) paths = gl::write_frames(context(), gl::demo::p64_geometry(), poses, scene::FrameOptions{}, dir);
  double bytes = 0;
  for (const std::string& p : paths) bytes += static_cast<double>(std::filesystem::file_size(p));
  state.counters["frame_bytes"] = bytes / static_cast<double>(paths.size());
  state.counters["frames_per_s"] = benchmark::Counter(
      static_cast<double>(poses.size()) * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_Frames)->Arg(120)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime()->MinTime(3.0);

void BM_RenderFrame(benchmark::State& state) {
  const gl::Antialias modes[] = {gl::Antialias::Coverage, gl::Antialias::Supersample2, gl::Antialias::Supersample4,
                                 gl::Antialias::Off};
  const gl::Antialias mode = modes[state.range(0)];
  const std::vector<scene::Pose> poses = gl::demo::firing_cycle(120);
  std::vector<scene::Scene> scenes;
  for (const size_t i : {0, 20, 40, 60, 80, 100}) scenes.push_back(frame_scene(poses, i));
  image::Image out;
  context().render(scenes[0], 1280, 720, out, mode);
  size_t k = 0;
  for (auto _ : state) context().render(scenes[k++ % scenes.size()], 1280, 720, out, mode);
}
BENCHMARK(BM_RenderFrame)->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

void BM_EncodeFrame(benchmark::State& state) {
  const std::vector<scene::Pose> poses = gl::demo::firing_cycle(120);
  image::Image frame;
  context().render(frame_scene(poses, 20), 1280, 720, frame);
  const std::string path = temp_dir() + ".png";
  image::PaletteMapper mapper(image::make_palette({&frame}, 64));
  image::Indexed indexed;
  for (auto _ : state) {
    if (state.range(0) == 0) {
      mapper.map(frame, indexed);
      image::write_png(indexed, path, {6, true, 64, 3, true});
    } else {
      image::write_png(frame, path, {6, true, 64});
    }
  }
  state.counters["png_bytes"] = static_cast<double>(std::filesystem::file_size(path));
  std::filesystem::remove(path);
}
BENCHMARK(BM_EncodeFrame)->DenseRange(0, 1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
