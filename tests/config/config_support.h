// Scaffolding shared by the configuration tests: the message of the InputError a load throws,
// and a fresh directory per test.
#pragma once
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "common/error.h"
#include "config/loader.h"

namespace recoil::config::testing {

// what() of the InputError that `f` throws, or a note that it threw none.
inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

inline std::string load_error(const std::string& text, const std::vector<std::string>& sets = {}) {
  return error_of([&] { load_from_string(text, "t.toml", sets); });
}

// A fresh directory for the files of the running test.
inline std::filesystem::path test_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const auto dir = std::filesystem::temp_directory_path() / ("recoil_config_test_" + std::to_string(getpid())) /
                   info->test_suite_name() / info->name();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace recoil::config::testing
