#include "assemble/common/progress.h"

#include <cstdio>

#include <gtest/gtest.h>

#include "assemble/common/error.h"

namespace assemble {
namespace {

TEST(ProgressBarTest, SilentWhenNotATerminal) {
  // Test runners redirect stderr; the bar must then print nothing.
  ::testing::internal::CaptureStderr();
  {
    ProgressBar bar("work", 10);
    for (std::size_t i = 0; i <= 10; ++i) bar.Update(i, "note");
  }
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

TEST(ErrorTest, ThrowUnlessCarriesTheValue) {
  try {
    ASSEMBLE_THROW_UNLESS(1 + 1 == 3, "bad value {}", 17);
    FAIL();
  } catch (const PreconditionError& e) {
    EXPECT_STREQ(e.what(), "bad value 17");
  }
}

TEST(ErrorDeathTest, DemandAbortsWithLocation) {
  EXPECT_DEATH(ASSEMBLE_DEMAND(1 + 1 == 3), "progress_test.cc:[0-9]+: failed condition");
}

}  // namespace
}  // namespace assemble
