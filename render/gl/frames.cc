#include "render/gl/frames.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <future>
#include <memory>
#include <mutex>
#include <system_error>
#include <thread>

#include "common/error.h"
#include "render/image/image.h"

namespace recoil::gl {
namespace {

void make_directory(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw OutputError("cannot create the frames directory '" + dir + "': " + ec.message());
}

std::string frame_name(const std::string& dir, size_t index, int digits) {
  std::string number = std::to_string(index);
  if (static_cast<int>(number.size()) < digits) number.insert(0, digits - number.size(), '0');
  return (std::filesystem::path(dir) / ("frame_" + number + ".png")).string();
}

// Frames are opaque flat drawings: 64-colour palette files (no visible difference; tests/render).
// One palette for the whole animation (the variance cut of the joint histogram of a few
// frames spread over it), so each frame only maps its colours (a cached look-up a run of
// pixels); UP-filtered rows and zlib's run-length strategy: a 1280x720 frame ~26 KB, about
// a third of level 6's time for 15 % more bytes (bench/frames_bench.cc).
constexpr image::PngOptions kFramePng{6, true, 64, 3, true};
// The contact sheet: one image, a palette of its own, zlib level 6 (half the size of Z_RLE).
constexpr image::PngOptions kSheetPng{6, true, 64};
constexpr int kPaletteColours = 64;
// Frames whose colours make the palette, spread evenly from the first to the last.
constexpr size_t kPaletteFrames = 5;

// Frames drawn at once (one OSMesa context each).
constexpr size_t kMaxFrameWorkers = 4;

// One pose drawn into `out`: the scene of poses[i] with poses[0..i) as its trace history.
void draw(OffscreenContext& context, const scene::Geometry& geometry, const std::vector<scene::Pose>& poses, size_t i,
          const scene::FrameOptions& options, std::vector<scene::Pose>& history, bool brief_hud, image::Image& out) {
  history.assign(poses.begin(), poses.begin() + static_cast<std::ptrdiff_t>(i));
  scene::Scene sc = scene::build_scene(geometry, poses[i], poses.front(), history, options);
  if (brief_hud && options.hud) sc.hud = scene::hud_lines(poses[i], options.magnify, /*brief=*/true);
  context.render(sc, options.width, options.height, out);
}

// The frames of one write_frames call: the palette frames first (kept in memory), then, once
// their palette is known, every frame mapped onto it and written.
struct Animation {
  const scene::Geometry& geometry;
  const std::vector<scene::Pose>& poses;
  const scene::FrameOptions& options;
  std::vector<std::string> paths;
  std::vector<size_t> sample;      // the palette frames, in order
  std::vector<image::Image> kept;  // their pixels
  std::vector<uint8_t> palette;    // set between the two passes
  std::atomic<size_t> next_sample{0}, next_frame{0};
  std::atomic<bool> stop{false};

  // Index of frame i among the palette frames, or sample.size().
  size_t kept_slot(size_t i) const {
    const auto it = std::lower_bound(sample.begin(), sample.end(), i);
    return it != sample.end() && *it == i ? static_cast<size_t>(it - sample.begin()) : sample.size();
  }

  void draw_samples(OffscreenContext& ctx, std::vector<scene::Pose>& history) {
    for (size_t k; !stop && (k = next_sample++) < sample.size();)
      draw(ctx, geometry, poses, sample[k], options, history, false, kept[k]);
  }

  void write_all(OffscreenContext& ctx, std::vector<scene::Pose>& history) {
    image::PaletteMapper mapper(palette);
    image::Image frame;
    image::Indexed indexed;
    for (size_t i; !stop && (i = next_frame++) < poses.size();) {
      const size_t slot = kept_slot(i);
      if (slot == sample.size()) draw(ctx, geometry, poses, i, options, history, false, frame);
      mapper.map(slot == sample.size() ? frame : kept[slot], indexed);
      image::write_png(indexed, paths[i], kFramePng);
    }
  }
};

// Runs work(context) on `workers` threads at once: `context` on this one, a context of their
// own on the others (a GL context is current on one thread at a time); `between` runs once, on
// one thread, after every worker has finished `first`. The first failure stops the others
// after their current frame and is rethrown.
template <class First, class Between, class Second>
void run_workers(OffscreenContext& context, size_t workers, std::atomic<bool>& stop, First first, Between between,
                 Second second) {
  std::mutex mutex;
  std::condition_variable done_first;
  size_t arrived = 0;
  bool between_done = false;
  std::exception_ptr error;
  auto fail = [&](std::exception_ptr e) {
    std::lock_guard lock(mutex);
    if (!error) error = e;
    stop = true;
  };
  auto work = [&](OffscreenContext& ctx) {
    std::vector<scene::Pose> history;
    try {
      first(ctx, history);
    } catch (...) {
      fail(std::current_exception());
    }
    {
      std::unique_lock lock(mutex);
      if (++arrived == workers) {
        if (!stop) try {
            between();
          } catch (...) {
            if (!error) error = std::current_exception();
            stop = true;
          }
        between_done = true;
        done_first.notify_all();
      } else {
        done_first.wait(lock, [&] { return between_done; });
      }
    }
    try {
      if (!stop) second(ctx, history);
    } catch (...) {
      fail(std::current_exception());
    }
  };
  std::vector<std::future<void>> others;
  for (size_t w = 1; w < workers; ++w)
    others.push_back(std::async(std::launch::async, [&] {
      std::unique_ptr<OffscreenContext> own;
      try {
        own = std::make_unique<OffscreenContext>();
      } catch (...) {
        fail(std::current_exception());
      }
      if (own) {
        work(*own);
        return;
      }
      std::unique_lock lock(mutex);  // no context: only arrive
      if (++arrived == workers) {
        between_done = true;
        done_first.notify_all();
      }
    }));
  work(context);
  for (auto& f : others) f.get();
  if (error) std::rethrow_exception(error);
}

}  // namespace

std::vector<std::string> write_frames(OffscreenContext& context, const scene::Geometry& geometry,
                                      const std::vector<scene::Pose>& poses, const scene::FrameOptions& options,
                                      const std::string& dir) {
  make_directory(dir);
  int digits = 4;
  for (size_t n = poses.size(); n > 10000; n /= 10) ++digits;
  Animation a{geometry, poses, options, {}, {}, {}, {}};
  for (size_t i = 0; i < poses.size(); ++i) a.paths.push_back(frame_name(dir, i, digits));
  if (poses.empty()) return a.paths;
  const size_t samples = std::min(kPaletteFrames, poses.size());
  for (size_t k = 0; k < samples; ++k) a.sample.push_back(samples == 1 ? 0 : k * (poses.size() - 1) / (samples - 1));
  a.sample.erase(std::unique(a.sample.begin(), a.sample.end()), a.sample.end());
  a.kept.resize(a.sample.size());

  const size_t workers =
      std::min<size_t>({std::max(1u, std::thread::hardware_concurrency()), kMaxFrameWorkers, poses.size()});
  run_workers(
      context, workers, a.stop, [&](OffscreenContext& ctx, std::vector<scene::Pose>& h) { a.draw_samples(ctx, h); },
      [&] {
        std::vector<const image::Image*> images;
        for (const image::Image& img : a.kept) images.push_back(&img);
        a.palette = image::make_palette(images, kPaletteColours);
      },
      [&](OffscreenContext& ctx, std::vector<scene::Pose>& h) { a.write_all(ctx, h); });
  return a.paths;
}

std::string find_ffmpeg() {
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/bin:/bin";
  for (size_t start = 0; start <= dirs.size();) {
    const size_t end = std::min(dirs.find(':', start), dirs.size());
    const std::string dir = dirs.substr(start, end - start);
    const std::string candidate = (dir.empty() ? std::string(".") : dir) + "/ffmpeg";
    if (access(candidate.c_str(), X_OK) == 0) return candidate;
    start = end + 1;
  }
  return "";
}

double video_timeout_s(size_t count) {
  if (const char* v = std::getenv("RECOIL_FFMPEG_TIMEOUT")) {
    char* end = nullptr;
    const double t = std::strtod(v, &end);
    if (end != v && *end == '\0' && t > 0 && std::isfinite(t)) return t;
  }
  return 60.0 + static_cast<double>(count);
}

void write_video(const std::string& ffmpeg, const std::string& dir, size_t count, double fps, const std::string& path) {
  if (count == 0) throw OutputError("video '" + path + "': no frames");
  int digits = 4;
  for (size_t n = count; n > 10000; n /= 10) ++digits;
  const std::string pattern = (std::filesystem::path(dir) / ("frame_%0" + std::to_string(digits) + "d.png")).string();
  const std::string log = path + ".log";
  char rate[32];
  std::snprintf(rate, sizeof rate, "%g", fps);
  // ultrafast: ~1.6 s of CPU for 120 frames at 1280x720 (veryfast: 3 s for a third of the size);
  // yuv420p and an even size for every browser's decoder; the index up front for streaming.
  std::vector<std::string> args{ffmpeg,
                                "-nostdin",
                                "-v",
                                "error",
                                "-y",
                                "-framerate",
                                rate,
                                "-i",
                                pattern,
                                "-frames:v",
                                std::to_string(count),
                                "-vf",
                                "scale=trunc(iw/2)*2:trunc(ih/2)*2",
                                "-c:v",
                                "libx264",
                                "-preset",
                                "ultrafast",
                                "-tune",
                                "animation",
                                "-crf",
                                "23",
                                "-pix_fmt",
                                "yuv420p",
                                "-movflags",
                                "+faststart",
                                path};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  // A process group of its own, so that a timeout kills whatever it started too.
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, ffmpeg.c_str(), &actions, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  if (spawned != 0) throw OutputError("video '" + path + "': cannot run " + ffmpeg + ": " + std::strerror(spawned));
  // A bounded wait: polled, since a child has no timeout of its own to wait on.
  const double timeout = video_timeout_s(count);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
  int status = 0;
  bool timed_out = false;
  for (;;) {
    const pid_t done = waitpid(pid, &status, WNOHANG);
    if (done == pid || (done < 0 && errno != EINTR)) break;
    if (std::chrono::steady_clock::now() >= deadline) {
      ::kill(-pid, SIGKILL);
      while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
      }
      timed_out = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (timed_out) {
    std::remove(log.c_str());
    std::remove(path.c_str());
    throw VideoTimedOut("ffmpeg did not finish within " + std::to_string(std::lround(timeout)) + " s for " +
                        std::to_string(count) + " frames and was stopped (RECOIL_FFMPEG_TIMEOUT=S sets the wait)");
  }
  std::string message;
  if (std::FILE* f = std::fopen(log.c_str(), "r")) {
    char line[512];
    while (std::fgets(line, sizeof line, f)) message = line;  // the last line says why
    std::fclose(f);
  }
  std::remove(log.c_str());
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::remove(path.c_str());
    while (!message.empty() && (message.back() == '\n' || message.back() == '\r')) message.pop_back();
    throw OutputError("video '" + path + "': ffmpeg failed" + (message.empty() ? "" : ": " + message));
  }
}

std::vector<std::string> write_frames(const scene::Geometry& geometry, const std::vector<scene::Pose>& poses,
                                      const scene::FrameOptions& options, const std::string& dir) {
  OffscreenContext context;
  return write_frames(context, geometry, poses, options, dir);
}

void write_contact_sheet(OffscreenContext& context, const scene::Geometry& geometry,
                         const std::vector<scene::Pose>& key_poses, const scene::FrameOptions& tile,
                         const std::string& path, int columns) {
  if (key_poses.empty()) throw OutputError("contact sheet '" + path + "': no key poses given");
  if (columns < 1)
    throw OutputError("contact sheet '" + path + "': columns must be >= 1, got " + std::to_string(columns));
  const int n = static_cast<int>(key_poses.size());
  const int cols = std::min(columns, n), rows = (n + cols - 1) / cols;
  const long long sheet_w = static_cast<long long>(cols) * tile.width;
  const long long sheet_h = static_cast<long long>(rows) * tile.height;
  if (tile.width < 1 || tile.height < 1 || sheet_w * sheet_h > (1LL << 26))
    throw OutputError("contact sheet '" + path + "': impossible size " + std::to_string(sheet_w) + "x" +
                      std::to_string(sheet_h));

  // Tiles are copied into place; a 1 px grey frame separates them.
  image::Image sheet(static_cast<int>(sheet_w), static_cast<int>(sheet_h), 0xffffffff);
  std::vector<scene::Pose> history;
  image::Image img;
  for (int k = 0; k < n; ++k) {
    draw(context, geometry, key_poses, static_cast<size_t>(k), tile, history, true, img);
    const int x0 = (k % cols) * tile.width, y0 = (k / cols) * tile.height;
    for (int y = 0; y < tile.height; ++y) {
      uint8_t* row = sheet.at(x0, y0 + y);
      std::copy_n(img.at(0, y), 4 * static_cast<size_t>(tile.width), row);
      const bool edge_row = y == 0 || y == tile.height - 1;
      for (int x = 0; x < tile.width; ++x)
        if (edge_row || x == 0 || x == tile.width - 1) std::fill_n(row + 4 * x, 3, static_cast<uint8_t>(150));
    }
  }
  image::write_png(sheet, path, kSheetPng);
}

void write_contact_sheet(const scene::Geometry& geometry, const std::vector<scene::Pose>& key_poses,
                         const scene::FrameOptions& tile, const std::string& path, int columns) {
  OffscreenContext context;
  write_contact_sheet(context, geometry, key_poses, tile, path, columns);
}

}  // namespace recoil::gl
