#include "retarget/pipeline/builtin_kinds.h"

namespace tb::pipeline::internal {

void RegisterXrCommandKinds(NodeRegistry& /*registry*/) {}

}  // namespace tb::pipeline::internal
