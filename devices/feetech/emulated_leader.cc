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
}

EmulatedSo101Leader::~EmulatedSo101Leader() { Close(); }

void EmulatedSo101Leader::Open() {
  bus_ = std::make_unique<EmulatedBus>(config_.bus);
  bus_->Start();
  leader_ = std::make_unique<So101Leader>(config_.leader);
  leader_->Open();
  set_state(devices::LifecycleState::kInactive);
}

void EmulatedSo101Leader::Activate() {
  leader_->Activate();
  set_state(devices::LifecycleState::kActive);
}

devices::ReadStatus EmulatedSo101Leader::Read(std::int64_t now_ns, JointStateFrame& frame) {
  const devices::ReadStatus status = leader_->Read(now_ns, frame);
  mutable_counters() = leader_->counters();
  return status;
}

void EmulatedSo101Leader::Deactivate() {
  if (leader_ && leader_->state() == devices::LifecycleState::kActive) leader_->Deactivate();
  set_state(devices::LifecycleState::kInactive);
}

void EmulatedSo101Leader::Close() {
  if (leader_) {
    if (leader_->state() == devices::LifecycleState::kActive) leader_->Deactivate();
    if (leader_->state() == devices::LifecycleState::kInactive) leader_->Close();
    leader_.reset();
  }
  if (bus_) {
    bus_->Stop();
    bus_.reset();
  }
  set_state(devices::LifecycleState::kUnconfigured);
}

}  // namespace tb::feetech
