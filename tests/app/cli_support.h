// Running the recoil binary from tests: exit code, stdout and stderr of one invocation.
#pragma once
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace cli {

struct Output {
  int code;
  std::string out, err;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A fresh scratch directory per test, removed at the end.
struct TempDir {
  std::filesystem::path path;
  TempDir() {
    char tmpl[] = "/tmp/recoil-test-XXXXXX";
    path = mkdtemp(tmpl);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
  std::filesystem::path write(const std::string& name, const std::string& text) const {
    std::ofstream(path / name) << text;
    return path / name;
  }
};

/// Runs `RECOIL_BINARY args` in `cwd`.
inline Output run(const std::string& args, const std::filesystem::path& cwd = std::filesystem::temp_directory_path()) {
  TempDir io;
  const std::string cmd = "cd '" + cwd.string() + "' && " RECOIL_BINARY " " + args + " >" + (io.path / "out").string() +
                          " 2>" + (io.path / "err").string() + " </dev/null";
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(io.path / "out"), slurp(io.path / "err")};
}

}  // namespace cli
