// So101Leader::Read does not allocate once warmed up, on the good path and on the fault paths (timeouts, bad
// checksums). Its own executable: it links the allocation counter, which replaces operator new.

#include <gtest/gtest.h>

#include "devices/feetech/emulated_bus.h"
#include "devices/feetech/so101_leader.h"
#include "tests/devices/emulator_fixture.h"
#include "tests/support/counting_allocator.h"

namespace tb::feetech {
namespace {

TEST(So101AllocationTest, ReadDoesNotAllocateAfterWarmUp) {
  testing::ScratchDir dir;
  EmulatedBusConfig bus_config;
  bus_config.faults = {.seed = 9, .drop_probability = 0.02, .corrupt_probability = 0.05};
  auto emulator = testing::StartEmulator(dir, bus_config);
  So101LeaderConfig config;
  config.port = emulator->link_path();
  config.timing.reply_timeout_us = 20000;
  So101Leader leader(config);
  leader.Open();
  leader.Activate();
  JointStateFrame frame;
  for (int k = 0; k < 10; ++k) leader.Read(testing::MonotonicNs(), frame);
  const long allocations = tb::testing::CountAllocations([&] {
    for (int k = 0; k < 100; ++k) leader.Read(testing::MonotonicNs(), frame);
  });
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(leader.bus_counters().checksum_errors + leader.counters().timeouts, 0);  // the fault paths ran
}

}  // namespace
}  // namespace tb::feetech
