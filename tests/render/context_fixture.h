// One OffscreenContext per test suite: the first draw of a context pays the LLVM JIT.
#pragma once
#include <gtest/gtest.h>

#include "render/gl/offscreen_context.h"

namespace recoil::test {

class ContextTest : public testing::Test {
 protected:
  static void SetUpTestSuite() { context_ = new gl::OffscreenContext(); }
  static void TearDownTestSuite() {
    delete context_;
    context_ = nullptr;
  }
  static inline gl::OffscreenContext* context_ = nullptr;
};

}  // namespace recoil::test
