#pragma once

// Shared by the device tests: an emulated SO-101 bus on a pty in a fresh temporary directory, and a monotonic
// clock for the loop's now_ns.

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "devices/feetech/emulated_bus.h"

namespace tb::feetech::testing {

inline std::int64_t MonotonicNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

/// A unique directory under the test temp dir, removed with the object.
class ScratchDir {
 public:
  ScratchDir() {
    static std::atomic<int> counter{0};
    path_ = std::filesystem::path(::testing::TempDir()) /
            ("tb_feetech_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  std::string File(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

/// Starts an emulator linked at <scratch>/so101 with `config` (its link_path is filled in).
inline std::unique_ptr<EmulatedBus> StartEmulator(const ScratchDir& dir, EmulatedBusConfig config) {
  config.link_path = dir.File("so101");
  auto bus = std::make_unique<EmulatedBus>(std::move(config));
  bus->Start();
  return bus;
}

}  // namespace tb::feetech::testing
