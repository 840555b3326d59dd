#pragma once

// EmulatedSo101Leader: the real SO-101 serial code path with no hardware. It starts an EmulatedBus on a pseudo-
// terminal (in this process, on its own thread) and reads it with the real So101Leader driver through the real
// SerialPort, so `teleopbench record --device emulated` and `teleopbench run --stream emulated` exercise the same
// bytes a user's leader arm would produce.

#include <memory>
#include <string>

#include "devices/feetech/emulated_bus.h"
#include "devices/feetech/so101_leader.h"
#include "devices/leader_device.h"

namespace tb::feetech {

struct EmulatedSo101LeaderConfig {
  /// link_path empty: a fresh path under the temporary directory. Its calibration, angle convention and ids are
  /// the leader's (set from `leader`).
  EmulatedBusConfig bus;
  So101LeaderConfig leader;  ///< port is set to the bus's link
};

class EmulatedSo101Leader final : public devices::LeaderDevice {
 public:
  explicit EmulatedSo101Leader(EmulatedSo101LeaderConfig config);
  ~EmulatedSo101Leader() override;

  const std::string& device_id() const override { return config_.leader.device_id; }
  std::vector<std::string> joint_names() const override { return So101JointNames(); }

  EmulatedBus& bus() { return *bus_; }

 protected:
  /// Starts the emulator, then opens the driver on it. @throws std::exception as EmulatedBus::Start and
  /// So101Leader::Open.
  void OnOpen() override;
  void OnActivate() override;
  devices::ReadStatus OnRead(std::int64_t now_ns, JointStateFrame& frame) override;
  void OnDeactivate() override;
  /// Closes the driver and stops the emulator.
  void OnClose() override;

 private:
  void StopEmulator();

  EmulatedSo101LeaderConfig config_;
  std::unique_ptr<EmulatedBus> bus_;
  std::unique_ptr<So101Leader> leader_;
};

}  // namespace tb::feetech
