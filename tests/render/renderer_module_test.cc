// The renderer module from the outside: commands that draw nothing do not map OSMesa or LLVM,
// and a renderer that cannot be loaded is an output failure (exit 4) naming where it looked.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

struct Outcome {
  int code;
  std::string out, err;
};

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Scratch {
  std::filesystem::path path;
  Scratch() {
    char tmpl[] = "/tmp/recoil-render-XXXXXX";
    path = mkdtemp(tmpl);
  }
  ~Scratch() { std::filesystem::remove_all(path); }
};

// Runs `env RECOIL_BINARY args` in a scratch directory.
Outcome run(const std::string& env, const std::string& args, const Scratch& dir) {
  const std::string cmd =
      "cd '" + dir.path.string() + "' && " + env + " " RECOIL_BINARY " " + args + " >out 2>err </dev/null";
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(dir.path / "out"), slurp(dir.path / "err")};
}

TEST(RendererModule, TheProgramDoesNotLinkOsmesaOrLlvm) {
  Scratch dir;
  // What the dynamic loader maps at start-up (the list ldd prints).
  const Outcome r = run("LD_TRACE_LOADED_OBJECTS=1", "", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("libc.so"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("OSMesa"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("LLVM"), std::string::npos) << r.out;
}

TEST(RendererModule, SimulateRunsWithoutTheRenderer) {
  Scratch dir;
  const Outcome r =
      run("RECOIL_RENDERER_MODULE=/nonexistent/librecoil_renderer.so", "simulate --shots 1 -o ts.csv", dir);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir.path / "ts.csv"));
}

TEST(RendererModule, AReportWithoutLoadableRendererExitsWith4NamingThePath) {
  Scratch dir;
  const Outcome r = run("RECOIL_RENDERER_MODULE=/nonexistent/librecoil_renderer.so", "report -o rep", dir);
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_NE(r.err.find("renderer module"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("/nonexistent/librecoil_renderer.so"), std::string::npos) << r.err;
}

TEST(RendererModule, AFileThatIsNotTheModuleIsRejectedWithTheLoaderReason) {
  Scratch dir;
  std::ofstream(dir.path / "fake.so") << "not a shared object\n";
  const Outcome r = run("RECOIL_RENDERER_MODULE=" + (dir.path / "fake.so").string(), "report -o rep", dir);
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_NE(r.err.find("fake.so"), std::string::npos) << r.err;
}

TEST(RendererModule, AReportWithZeroFramesNeedsNoRendererAndHasNoAnimation) {
  Scratch dir;
  const Outcome r =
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
