#include "devices/feetech/emulated_leader.h"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <utility>

namespace tb::feetech {
namespace {

std::string FreshLinkPath() {
  static std::atomic<int> counter{0};
  return (std::filesystem::temp_directory_path() /
          ("teleopbench-so101-" + std::to_string(::getpid()) + "-" + std::to_string(counter.fetch_add(1))))
      .string();
}

}  // namespace

EmulatedSo101Leader::EmulatedSo101Leader(EmulatedSo101LeaderConfig config) : config_(std::move(config)) {
  if (config_.bus.link_path.empty()) config_.bus.link_path = FreshLinkPath();
  config_.leader.port = config_.bus.link_path;
  config_.leader.baud_rate = config_.bus.baud_rate;
  // The servos invert the driver's own rule, so that the driver reads the trace back whatever its calibration and
  // convention; and they answer at the ids the calibration gives.
  config_.bus.calibration = config_.leader.calibration;
  config_.bus.angle_convention = config_.leader.angle_convention;
  if (config_.leader.calibration) {
    for (std::size_t i = 0; i < kSo101Joints; ++i) {
      if (const MotorCalibration* motor = config_.leader.calibration->Find(kSo101JointNames[i])) {
        config_.bus.ids[i] = static_cast<std::uint8_t>(motor->id);
      }
    }
  }
}

EmulatedSo101Leader::~EmulatedSo101Leader() { StopEmulator(); }  // the hooks are not called from a destructor

void EmulatedSo101Leader::OnOpen() {
  bus_ = std::make_unique<EmulatedBus>(config_.bus);
  bus_->Start();
  leader_ = std::make_unique<So101Leader>(config_.leader);
  // If this throws, the emulator keeps running until the next Open replaces it or the destructor stops it.
  leader_->Open();
}

void EmulatedSo101Leader::OnActivate() { leader_->Activate(); }

devices::ReadStatus EmulatedSo101Leader::OnRead(std::int64_t now_ns, JointStateFrame& frame) {
  const devices::ReadStatus status = leader_->Read(now_ns, frame);
  // The read counts are LeaderDevice's own; the driver's fault counters are copied.
  devices::DeviceCounters& counters = mutable_counters();
  counters.timeouts = leader_->counters().timeouts;
  counters.checksum_errors = leader_->counters().checksum_errors;
  counters.reconnects = leader_->counters().reconnects;
  return status;
}

void EmulatedSo101Leader::OnDeactivate() { leader_->Deactivate(); }

void EmulatedSo101Leader::OnClose() { StopEmulator(); }

void EmulatedSo101Leader::StopEmulator() {
  if (leader_) {
    leader_->Close();
    leader_.reset();
  }
  if (bus_) {
    bus_->Stop();
    bus_.reset();
  }
}

}  // namespace tb::feetech
