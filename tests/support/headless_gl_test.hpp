#pragma once
// A GoogleTest fixture with one headless OpenGL 4.5 context (EGL; llvmpipe in CI) per test
// suite, for the GL tests: `class MyGL : public testing::HeadlessGLTest {};`.

#include <memory>

#include <gtest/gtest.h>

#include "echoslice/render/headless_context.hpp"

namespace echoslice::testing {

class HeadlessGLTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { context_ = render::HeadlessContext::create(); }
  static void TearDownTestSuite() { context_.reset(); }
  static inline std::unique_ptr<render::HeadlessContext> context_;
};

}  // namespace echoslice::testing
