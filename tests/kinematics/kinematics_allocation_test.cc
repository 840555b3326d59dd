// Proves that forward kinematics and the queries a per-frame node uses do not allocate once Data exists.
//
// Two counters, because there are two ways to the heap: std containers go through operator new (counted by
// tests/support/counting_allocator, linked in), while Eigen allocates dynamic matrices with std::malloc directly.
// This executable is linked with -Wl,--wrap=malloc, which sends every malloc call made by the statically linked
// objects -- our libraries, where Eigen's allocation code is inlined -- through __wrap_malloc below.

#include <atomic>
#include <cmath>
#include <cstddef>
#include <string>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "retarget/kinematics/forward_kinematics.h"
#include "retarget/kinematics/model.h"
#include "tests/support/counting_allocator.h"

namespace {
std::atomic<long> g_mallocs{0};
}  // namespace

extern "C" void* __real_malloc(std::size_t size);
extern "C" void* __wrap_malloc(std::size_t size) {
  g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __real_malloc(size);
}

namespace tb::kin {
namespace {

using tb::testing::CountAllocations;

// Allocations through operator new plus direct malloc calls made while `body` runs.
template <typename Body>
long CountHeapUse(Body&& body) {
  const long mallocs_before = g_mallocs.load();
  const long news = CountAllocations(body);
  return news + (g_mallocs.load() - mallocs_before);
}

TEST(KinematicsAllocationTest, CountersSeeEigenAndStdAllocations) {
  // The counters must be able to fail.
  EXPECT_GE(CountHeapUse([] {
              Eigen::VectorXd v = Eigen::VectorXd::Ones(100);
              asm volatile("" : : "r"(v.data()) : "memory");
            }),
            1);
  EXPECT_GE(CountHeapUse([] {
              std::string s(100, 'x');
              asm volatile("" : : "r"(s.data()) : "memory");
            }),
            1);
}

constexpr int kFrames = 1000;

TEST(KinematicsAllocationTest, ForwardKinematicsPoseAndJacobianDoNotAllocate) {
  for (const char* file : {"/tests/data/so101_new_calib.urdf", "/tests/data/branched_mixed.urdf"}) {
    SCOPED_TRACE(file);
    const Model model = Model::FromUrdfFile(std::string(TB_SOURCE_DIR) + file);
    Data data(model);
    const auto nq = static_cast<Eigen::Index>(model.num_joints());
    Eigen::VectorXd q = Eigen::VectorXd::Zero(nq);
    Eigen::MatrixXd J(6, nq);
    const LinkIndex last{model.num_links() - 1};
    double checksum = 0.0;
    const long allocations = CountHeapUse([&] {
      for (int f = 0; f < kFrames; ++f) {
        q.setConstant(1e-3 * f);
        ForwardKinematics(model, data, q);
        const Pose pose = LinkPose(model, data, last);
        LinkJacobian(model, data, last, J);
        checksum += pose[0] + LinkTransform(model, data, last).translation().z() + J(0, 0);
      }
    });
    EXPECT_EQ(allocations, 0);
    EXPECT_TRUE(std::isfinite(checksum));
  }
}

}  // namespace
}  // namespace tb::kin
