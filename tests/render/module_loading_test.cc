// The plot module and the MPI module from the outside (common/module_loader.h): commands that
// draw nothing map neither Cairo, Pango nor fontconfig, one-process runs never map Open MPI, and a
// module that cannot be loaded is an output failure (exit 4) naming every place looked at.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tests/app/cli_support.h"

namespace {

using cli::Output;
using Scratch = cli::TempDir;

// Runs `env RECOIL_BINARY args` in a scratch directory.
Output run(const std::string& env, const std::string& args, const Scratch& dir) {
  return cli::run(args, dir.path, env);
}

// The libraries that only the modules may bring in.
constexpr const char* kModuleLibraries[] = {"libcairo", "libpango", "libfontconfig", "libharfbuzz",
                                            "libglib",  "libmpi",   "libopen-pal",   "libhwloc"};

// The shared objects the dynamic loader opened during a run (LD_DEBUG=files, on stderr).
std::string opened_files(const std::string& args, const Scratch& dir) {
  const Output r = run("LD_DEBUG=files", args, dir);
  EXPECT_EQ(r.code, 0) << args << ":\n" << r.err.substr(0, 2000);
  std::string files;
  for (size_t at = r.err.find("file="); at != std::string::npos; at = r.err.find("file=", at + 1))
    files += r.err.substr(at, r.err.find(' ', at) - at) + "\n";
  return files;
}

TEST(PlotModule, TheProgramLinksNeitherCairoPangoFontconfigNorOpenMpi) {
  Scratch dir;
  const Output r = run("LD_TRACE_LOADED_OBJECTS=1", "", dir);  // what ldd prints
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("libc.so"), std::string::npos) << r.out;
  for (const char* lib : kModuleLibraries) EXPECT_EQ(r.out.find(lib), std::string::npos) << lib << " in\n" << r.out;
}

TEST(PlotModule, CommandsThatDrawNothingOpenNoModuleAndNoneOfItsLibraries) {
  Scratch dir;
  for (const std::string args :
       {"--version", "--help", "simulate --help", "simulate --shots 2 -o ts.csv", "synth -o synth.csv", "schema"}) {
    const std::string files = opened_files(args, dir);
    EXPECT_NE(files.find("libstdc++"), std::string::npos) << args << ": LD_DEBUG printed nothing:\n" << files;
    EXPECT_EQ(files.find("librecoil_"), std::string::npos) << args << ":\n" << files;
    for (const char* lib : kModuleLibraries) EXPECT_EQ(files.find(lib), std::string::npos) << args << ": " << lib;
  }
}

TEST(PlotModule, AReportLoadsThePlotModuleBesideTheProgram) {
  Scratch dir;
  const std::string files = opened_files("report --set report.frames=0 -o rep -q", dir);
  EXPECT_NE(files.find("librecoil_plot_module.so"), std::string::npos) << files;
  EXPECT_NE(files.find("libcairo"), std::string::npos) << files;
  EXPECT_EQ(files.find("librecoil_renderer.so"), std::string::npos) << "no frames, no renderer:\n" << files;
  EXPECT_TRUE(std::filesystem::exists(dir.path / "rep" / "p64" / "report.pdf"));
}

TEST(PlotModule, SimulateRunsWithoutThePlotModule) {
  Scratch dir;
  const Output r = run("RECOIL_PLOT_MODULE=/nonexistent/librecoil_plot_module.so", "simulate --shots 1 -o ts.csv", dir);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir.path / "ts.csv"));
}

TEST(PlotModule, AReportWithoutLoadablePlotModuleExitsWith4NamingThePathAndTheOverride) {
  Scratch dir;
  const Output r =
      run("RECOIL_PLOT_MODULE=/nonexistent/librecoil_plot_module.so", "report --set report.frames=0 -o rep", dir);
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_NE(r.err.find("cannot load the plot module"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("/nonexistent/librecoil_plot_module.so: no such file"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("RECOIL_PLOT_MODULE"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir.path / "rep" / "p64" / "report.pdf"));
}

TEST(PlotModule, ASweepWithoutLoadablePlotModuleExitsWith4BeforeCommittingItsDirectory) {
  Scratch dir;
  const Output r =
      run("RECOIL_PLOT_MODULE=/nonexistent/librecoil_plot_module.so",
          "sweep " RECOIL_SOURCE_DIR "/reports/p64.toml --set series.shots=1 --vary spring.k=900,1000 -o sw -q", dir);
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_NE(r.err.find("/nonexistent/librecoil_plot_module.so"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir.path / "sw" / "sweep.csv"));
}

TEST(PlotModule, AFileThatIsNotAModuleIsRejectedWithTheLoaderReason) {
  Scratch dir;
  std::ofstream(dir.path / "fake.so") << "not a shared object\n";
  const Output r =
      run("RECOIL_PLOT_MODULE=" + (dir.path / "fake.so").string(), "report --set report.frames=0 -o rep", dir);
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_NE(r.err.find("fake.so: "), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("no such file"), std::string::npos) << r.err;
}

TEST(PlotModule, AnotherModuleOfTheProgramIsNotTakenForThePlotModule) {
  Scratch dir;
  const Output r = run("RECOIL_PLOT_MODULE=" RECOIL_RENDERER_MODULE_PATH, "report --set report.frames=0 -o rep", dir);
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_NE(r.err.find("no recoil_plot_module (not a recoil plot module)"), std::string::npos) << r.err;
}

TEST(PlotModule, AModuleOfAnotherVersionIsRejectedAsStale) {
  Scratch dir;
  const Output r = run("RECOIL_PLOT_MODULE=" STALE_PLOT_MODULE_PATH, "report --set report.frames=0 -o rep", dir);
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_NE(r.err.find("module version"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("a stale build?"), std::string::npos) << r.err;
}

#ifndef RECOIL_MPIEXEC
// Without MPI the tests below say so (a skip with its reason) instead of vanishing.
TEST(MpiModule, AOneProcessMonteCarloRunOpensNeitherTheMpiModuleNorOpenMpi) {
  GTEST_SKIP() << "no mpiexec was found when the build was configured (Debian: openmpi-bin, libopenmpi-dev)";
}
TEST(MpiModule, UnderMpirunWithoutLoadableMpiModuleEveryRankExitsWith4NamingThePath) {
  GTEST_SKIP() << "no mpiexec was found when the build was configured (Debian: openmpi-bin, libopenmpi-dev)";
}
#else
constexpr const char* kMonteCarlo =
    "montecarlo --samples 8 --dist 'spring.k=normal(1000 N/m, 40 N/m)' --set report.frames=0 -j 1 -q";

TEST(MpiModule, AOneProcessMonteCarloRunOpensNeitherTheMpiModuleNorOpenMpi) {
  Scratch dir;
  const std::string files = opened_files(std::string(kMonteCarlo) + " -o mc", dir);
  EXPECT_NE(files.find("librecoil_plot_module.so"), std::string::npos) << "its report:\n" << files;
  EXPECT_EQ(files.find("librecoil_mpi_module"), std::string::npos) << files;
  EXPECT_EQ(files.find("libmpi"), std::string::npos) << files;
}

// Runs `mpirun -np 2 RECOIL_BINARY args` in `dir` with `env` passed to the ranks.
Output mpirun(const std::string& env, const std::string& args, const Scratch& dir) {
  Scratch io;
  const std::string cmd = "cd '" + dir.path.string() + "' && " + env +
                          " " RECOIL_MPIEXEC
                          " -np 2 --oversubscribe --allow-run-as-root -x RECOIL_MPI_MODULE " RECOIL_BINARY " " +
                          args + " >" + (io.path / "out").string() + " 2>" + (io.path / "err").string() + " </dev/null";
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, cli::slurp(io.path / "out"), cli::slurp(io.path / "err")};
}

TEST(MpiModule, UnderMpirunWithoutLoadableMpiModuleEveryRankExitsWith4NamingThePath) {
  Scratch dir;
  const Output r =
      mpirun("RECOIL_MPI_MODULE=/nonexistent/librecoil_mpi_module.so", std::string(kMonteCarlo) + " -o mc", dir);
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_NE(r.err.find("cannot load the MPI module"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("/nonexistent/librecoil_mpi_module.so: no such file"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir.path / "mc" / "montecarlo.json"));
}
#endif

}  // namespace
