// The renderer module from the outside: commands that draw nothing do not map OSMesa or LLVM,
// and a renderer that cannot be loaded is an output failure (exit 4) naming where it looked.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tests/app/cli_support.h"

namespace {

using cli::Output;
using cli::slurp;
using Scratch = cli::TempDir;

// Runs `env RECOIL_BINARY args` in a scratch directory.
Output run(const std::string& env, const std::string& args, const Scratch& dir) {
  return cli::run(args, dir.path, env);
}

TEST(RendererModule, TheProgramDoesNotLinkOsmesaOrLlvm) {
  Scratch dir;
  // What the dynamic loader maps at start-up (the list ldd prints).
  const Output r = run("LD_TRACE_LOADED_OBJECTS=1", "", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("libc.so"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("OSMesa"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("LLVM"), std::string::npos) << r.out;
}

TEST(RendererModule, SimulateRunsWithoutTheRenderer) {
  Scratch dir;
  const Output r =
      run("RECOIL_RENDERER_MODULE=/nonexistent/librecoil_renderer.so", "simulate --shots 1 -o ts.csv", dir);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir.path / "ts.csv"));
}

TEST(RendererModule, AReportWithoutLoadableRendererExitsWith4NamingThePath) {
  Scratch dir;
  const Output r = run("RECOIL_RENDERER_MODULE=/nonexistent/librecoil_renderer.so", "report -o rep", dir);
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_NE(r.err.find("renderer module"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("/nonexistent/librecoil_renderer.so"), std::string::npos) << r.err;
}

TEST(RendererModule, AFileThatIsNotTheModuleIsRejectedWithTheLoaderReason) {
  Scratch dir;
  std::ofstream(dir.path / "fake.so") << "not a shared object\n";
  const Output r = run("RECOIL_RENDERER_MODULE=" + (dir.path / "fake.so").string(), "report -o rep", dir);
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_NE(r.err.find("fake.so"), std::string::npos) << r.err;
}

TEST(RendererModule, AReportWithZeroFramesNeedsNoRendererAndHasNoAnimation) {
  Scratch dir;
  const Output r =
      run("RECOIL_RENDERER_MODULE=/nonexistent/librecoil_renderer.so", "report --set report.frames=0 -o rep", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::filesystem::path out = dir.path / "rep" / "p64";
  EXPECT_TRUE(std::filesystem::exists(out / "report.pdf"));
  EXPECT_FALSE(std::filesystem::exists(out / "frames"));
  EXPECT_FALSE(std::filesystem::exists(out / "plots" / "contact_sheet.png"));
  const std::string html = slurp(out / "index.html");
  EXPECT_EQ(html.find("id=\"player\""), std::string::npos);
  EXPECT_EQ(html.find("Animation"), std::string::npos);
}

}  // namespace
