#include "retarget/core/error.h"

#include <cstdio>
#include <cstdlib>

namespace tb::internal {

void AbortWithMessage(const char* file, int line, const char* condition) {
  std::fprintf(stderr, "teleopbench internal error: %s:%d: TB_DEMAND(%s) failed\n", file, line, condition);
  std::abort();
}

}  // namespace tb::internal
