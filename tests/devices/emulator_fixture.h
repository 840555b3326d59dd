#pragma once

// Shared by the device tests: an emulated SO-101 bus on a pty in a scratch folder, and a monotonic clock for the
// loop's now_ns.

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "devices/feetech/emulated_bus.h"
#include "tests/support/scratch_dir.h"

namespace tb::feetech::testing {

inline std::int64_t MonotonicNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

using tb::testing::ScratchDir;

/// Starts an emulator linked at <scratch>/so101 with `config` (its link_path is filled in).
inline std::unique_ptr<EmulatedBus> StartEmulator(const ScratchDir& dir, EmulatedBusConfig config) {
  config.link_path = dir.File("so101");
  auto bus = std::make_unique<EmulatedBus>(std::move(config));
  bus->Start();
  return bus;
}

}  // namespace tb::feetech::testing
