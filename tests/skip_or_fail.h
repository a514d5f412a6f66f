#ifndef D2DELTA_TESTS_SKIP_OR_FAIL_H_
#define D2DELTA_TESTS_SKIP_OR_FAIL_H_

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>

namespace d2delta::testing {

// Whether the tests run in CI (CI=true; .ci/run sets it).
inline bool InCi() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && std::strcmp(ci, "true") == 0;
}

}  // namespace d2delta::testing

// For a test that cannot run because a tool is missing or did not start
// (socat, say): it skips, except with CI=true, where it fails, so that CI is
// never green without the coverage it claims (docs/dev/testing.md). Skips by
// build variant (under a sanitizer) use GTEST_SKIP() directly.
#define D2DELTA_SKIP_OR_FAIL(why)                                       \
  do {                                                                  \
    if (::d2delta::testing::InCi()) {                                   \
      GTEST_FAIL() << why << " (CI=true: a missing tool is a failure)"; \
    } else {                                                            \
      GTEST_SKIP() << why;                                              \
    }                                                                   \
  } while (0)

#endif  // D2DELTA_TESTS_SKIP_OR_FAIL_H_
