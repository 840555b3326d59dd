#include "devices/feetech/emulated_bus.h"

#include "devices/profile_leader.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/prctl.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string_view>

#include "devices/feetech/protocol.h"
#include "retarget/core/atomic_file.h"
#include "retarget/core/error.h"

namespace tb::feetech {
namespace {

constexpr double kSyntheticRateHz = 90.0;
// Replies to an id nobody asked for: the real id moved by this much.
constexpr std::uint8_t kWrongIdShift = 16;
// How long the emulator keeps polling for the next request after serving one (wire-time mode only).
constexpr std::int64_t kSpinAfterRequestNs = 300'000;

std::int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Marks a control call waiting for the mutex, so that the serving thread's read loop steps aside.
class ControlGuard {
 public:
  explicit ControlGuard(std::atomic<int>& pending) : pending_(pending) { ++pending_; }
  ~ControlGuard() { --pending_; }
  ControlGuard(const ControlGuard&) = delete;
  ControlGuard& operator=(const ControlGuard&) = delete;

 private:
  std::atomic<int>& pending_;
};

std::int64_t WireNs(std::size_t bytes, int baud_rate) {
  return static_cast<std::int64_t>(bytes) * 10 * 1'000'000'000 / baud_rate;
}


}  // namespace

std::array<double, kSo101Joints> SyntheticLeaderJoints(std::int64_t frame) {
  static const devices::ProfileLeaderConfig kUpstream{.profile = devices::LeaderProfile::kUpstream,
                                                      .rate_hz = kSyntheticRateHz};
  const double t_s = static_cast<double>(frame) / kSyntheticRateHz;
  std::array<double, kSo101Joints> joints{};
  for (std::size_t i = 0; i < kSo101Joints; ++i) joints[i] = devices::ProfileValue(kUpstream, i, t_s);
  return joints;
}

int EmulatedActualTicks(std::size_t index, double value) {
  const int ticks = kEmulatedHomeTicks + static_cast<int>(std::lround(value * kTicksPerTurn / (2.0 * std::numbers::pi)));
  if (index == kGripperIndex) return std::clamp(ticks, kEmulatedGripperMinTicks, kEmulatedGripperMaxTicks);
  return ticks;
}

namespace {

// Whether the emulator may put its link at `path`: nothing is there, or a symlink to a pseudo-terminal (ours from
// an earlier run). Anything else is someone's file, which replacing the link (and removing it at exit) would destroy.
bool MayPlaceLinkAt(const std::string& path) {
  std::error_code error;
  const std::filesystem::file_status status = std::filesystem::symlink_status(path, error);
  if (!std::filesystem::exists(status)) return true;
  if (!std::filesystem::is_symlink(status)) return false;
  return std::filesystem::read_symlink(path, error).string().starts_with("/dev/pts/") && !error;
}

}  // namespace

EmulatedBus::EmulatedBus(EmulatedBusConfig config) : config_(std::move(config)), rng_(config_.faults.seed) {
  TB_THROW_UNLESS(!config_.link_path.empty(), "EmulatedBus(): the link path is empty");
  TB_THROW_UNLESS(MayPlaceLinkAt(config_.link_path), "EmulatedBus(): the link path '", config_.link_path,
                  "' exists and is not a link to a pseudo-terminal; refusing to replace it (choose a free path)");
  TB_THROW_UNLESS(config_.baud_rate > 0, "EmulatedBus(): baud rate ", config_.baud_rate, " is not positive");
  TB_THROW_UNLESS(config_.return_delay_us >= 0 && config_.return_delay_us <= 2 * 255, "EmulatedBus(): return delay ",
                  config_.return_delay_us, " us is outside [0, 510]");
  const std::vector<JointStateFrame>& frames = config_.trace.frames;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    std::array<double, kSo101Joints> row{};
    std::vector<std::string> missing;
    for (std::size_t i = 0; i < kSo101Joints; ++i) {
      const JointSample* sample = frames[k].Find(kSo101JointNames[i]);
      if (sample == nullptr) {
        missing.emplace_back(kSo101JointNames[i]);
      } else {
        row[i] = sample->position;
      }
    }
    if (!missing.empty()) {
      std::vector<std::string> present;
      for (const JointSample& sample : frames[k].joints) present.push_back(sample.name);
      TB_THROW("EmulatedBus(): trace frame ", k, " has no joint ", FormatNameList(missing), "; it has ",
               FormatNameList(present), "; the emulator needs every SO-101 joint");
    }
    trace_time_s_.push_back(static_cast<double>(frames[k].sample_time_ns - frames.front().sample_time_ns) * 1e-9);
    trace_rows_.push_back(row);
  }
  if (config_.calibration) {
    for (std::size_t i = 0; i < kSo101Joints; ++i) {
      const MotorCalibration* motor = config_.calibration->Find(kSo101JointNames[i]);
      if (motor == nullptr) {
        std::vector<std::string> names;
        for (const MotorCalibration& m : config_.calibration->motors) names.push_back(m.name);
        TB_THROW("EmulatedBus(): the calibration has no joint '", kSo101JointNames[i], "'; it has ",
                 FormatNameList(names));
      }
      motors_[i] = *motor;
      conversions_[i] = JointConversion(*motor, i == kGripperIndex, config_.angle_convention);
    }
  }
  for (std::size_t i = 0; i < kSo101Joints; ++i) {
    Servo& servo = servos_[i];
    servo.id = config_.ids[i];
    // A LeRobot-calibrated servo holds the file's offset (0 without a calibration, or for a plain-text one).
    StoreU16(EncodeSignMagnitude(motors_[i].homing_offset, kHomingOffsetSignBit), &servo.table[reg::kHomingOffset]);
    StoreU16(kModelSts3215, &servo.table[reg::kModelNumber]);
    servo.table[reg::kId] = servo.id;
    servo.table[reg::kReturnDelay] = static_cast<std::uint8_t>(config_.return_delay_us / 2);
    StoreU16(0, &servo.table[reg::kMinPositionLimit]);
    StoreU16(kMaxPositionTicks, &servo.table[reg::kMaxPositionLimit]);
    servo.table[reg::kTorqueEnable] = 1;  // as after power-up of a follower: the driver must switch it off
    servo.table[reg::kLock] = 1;
  }
}

EmulatedBus::~EmulatedBus() { Stop(); }

bool EmulatedBus::OpenPty(std::string& error) {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (master < 0) {
    error = std::string("posix_openpt failed: ") + std::strerror(errno);
    return false;
  }
  char name[128];
  if (::grantpt(master) != 0 || ::unlockpt(master) != 0 || ::ptsname_r(master, name, sizeof(name)) != 0) {
    error = std::string("cannot set up the pty: ") + std::strerror(errno);
    ::close(master);
    return false;
  }
  const int slave = ::open(name, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (slave < 0) {
    error = std::string("cannot open '") + name + "': " + std::strerror(errno);
    ::close(master);
    return false;
  }
  // Raw from the start: no echo or line editing of bytes sent before the driver configures the port.
  termios tio{};
  if (::tcgetattr(slave, &tio) == 0) {
    ::cfmakeraw(&tio);
    ::tcsetattr(slave, TCSANOW, &tio);
  }
  // Replace the link atomically: a driver reconnecting never sees a missing or half-made link. Checked again here:
  // something may have taken the path between an unplug and a replug.
  if (!MayPlaceLinkAt(config_.link_path)) {
    error = "the path exists and is not a link to a pseudo-terminal; refusing to replace it";
    ::close(slave);
    ::close(master);
    return false;
  }
  const std::string temporary = NewTemporaryPath(config_.link_path).string();
  if (::symlink(name, temporary.c_str()) != 0 || ::rename(temporary.c_str(), config_.link_path.c_str()) != 0) {
    error = "cannot link '" + config_.link_path + "' to " + name + ": " + std::strerror(errno);
    ::unlink(temporary.c_str());
    ::close(slave);
    ::close(master);
    return false;
  }
  master_fd_ = master;
  slave_fd_ = slave;
  slave_path_ = name;
  rx_size_ = 0;
  plugged_ = true;
  return true;
}

void EmulatedBus::ClosePty() {
  if (!plugged_) return;
  // Remove the link only if it is still ours.
  std::error_code ec;
  if (std::filesystem::is_symlink(config_.link_path, ec) &&
      std::filesystem::read_symlink(config_.link_path, ec) == slave_path_) {
    ::unlink(config_.link_path.c_str());
  }
  ::close(slave_fd_);
  ::close(master_fd_);
  master_fd_ = slave_fd_ = -1;
  slave_path_.clear();
  plugged_ = false;
}

void EmulatedBus::Start() {
  TB_THROW_UNLESS(!thread_.joinable(), "EmulatedBus::Start(): '", config_.link_path, "' is already running");
  {
    std::lock_guard lock(mutex_);
    std::string error;
    if (!OpenPty(error)) TB_THROW("EmulatedBus::Start(): '", config_.link_path, "': ", error);
    want_plugged_ = true;
  }
  wake_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  TB_THROW_UNLESS(wake_fd_ >= 0, "EmulatedBus::Start(): eventfd failed: ", std::strerror(errno));
  stop_ = false;
  start_ns_ = NowNs();
  thread_ = std::thread([this] { Run(); });
}

void EmulatedBus::Wake() {
  const std::uint64_t one = 1;
  if (wake_fd_ < 0) return;
  [[maybe_unused]] const ssize_t n = ::write(wake_fd_, &one, sizeof(one));
}

void EmulatedBus::Stop() {
  if (thread_.joinable()) {
    stop_ = true;
    Wake();
    thread_.join();
  }
  std::lock_guard lock(mutex_);
  ClosePty();
  if (wake_fd_ >= 0) {
    ::close(wake_fd_);
    wake_fd_ = -1;
  }
}

void EmulatedBus::Unplug() {
  const ControlGuard control(control_pending_);
  std::unique_lock lock(mutex_);
  want_plugged_ = false;
  if (!thread_.joinable()) {
    ClosePty();
    return;
  }
  Wake();
  changed_.wait(lock, [&] { return !plugged_; });
}

void EmulatedBus::Replug() {
  const ControlGuard control(control_pending_);
  std::unique_lock lock(mutex_);
  want_plugged_ = true;
  replug_error_.clear();
  if (!thread_.joinable()) {
    std::string error;
    if (!plugged_ && !OpenPty(error)) TB_THROW("EmulatedBus::Replug(): '", config_.link_path, "': ", error);
    return;
  }
  Wake();
  changed_.wait(lock, [&] { return plugged_ || !replug_error_.empty(); });
  if (!plugged_) TB_THROW("EmulatedBus::Replug(): '", config_.link_path, "': ", replug_error_);
}

std::string EmulatedBus::slave_path() const {
  const ControlGuard control(control_pending_);
  std::lock_guard lock(mutex_);
  return slave_path_;
}

int EmulatedBus::homing_offset(std::uint8_t id) const {
  const ControlGuard control(control_pending_);
  std::lock_guard lock(mutex_);
  for (const Servo& servo : servos_) {
    if (servo.id == id) return DecodeSignMagnitude(LoadU16(&servo.table[reg::kHomingOffset]), kHomingOffsetSignBit);
  }
  return 0;
}

int EmulatedBus::torque_enable(std::uint8_t id) const {
  const ControlGuard control(control_pending_);
  std::lock_guard lock(mutex_);
  for (const Servo& servo : servos_) {
    if (servo.id == id) return servo.table[reg::kTorqueEnable];
  }
  return -1;
}

void EmulatedBus::Run() {
  // Replies are paced to a few microseconds; the default 50 us timer slack would dominate the wire-time model.
  ::prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  while (!stop_) {
    int fd = -1;
    {
      std::lock_guard lock(mutex_);
      if (want_plugged_ != plugged_) {
        if (want_plugged_) {
          if (!OpenPty(replug_error_)) want_plugged_ = false;
        } else {
          ClosePty();
        }
        changed_.notify_all();
      }
      fd = master_fd_;
    }
    pollfd fds[2] = {{wake_fd_, POLLIN, 0}, {fd, POLLIN, 0}};
    const int ready = ::poll(fds, fd >= 0 ? 2 : 1, 100);
    if (ready <= 0) continue;
    if ((fds[0].revents & POLLIN) != 0) {
      std::uint64_t value;
      [[maybe_unused]] const ssize_t n = ::read(wake_fd_, &value, sizeof(value));
      continue;
    }
    if (fd < 0) continue;
    if ((fds[1].revents & POLLIN) == 0) {
      // A hang-up with no data cannot happen while we hold the slave open, but never spin on it.
      ::usleep(1000);
      continue;
    }
    // After a request, the next one usually follows within a read period: keep reading the master for a while
    // instead of sleeping in poll, whose wake-up latency (tens of microseconds) would otherwise add to the
    // modelled wire time of every transaction. The lock is taken per read so that Unplug and the accessors get in.
    std::int64_t spin_until = 0;
    while (!stop_ && control_pending_.load() == 0) {
      {
        std::lock_guard lock(mutex_);
        if (master_fd_ != fd || want_plugged_ != plugged_) break;
        if (ServeAvailable(fd)) {
          spin_until = config_.model_wire_time ? NowNs() + kSpinAfterRequestNs : 0;
          continue;
        }
      }
      if (NowNs() >= spin_until) break;
    }
  }
}

bool EmulatedBus::ServeAvailable(int fd) {
  {
    const ssize_t n = ::read(fd, rx_.data() + rx_size_, rx_.size() - rx_size_);
    if (n <= 0) return false;
    const std::int64_t received_ns = NowNs();
    rx_size_ += static_cast<std::size_t>(n);
    std::size_t offset = 0;
    while (true) {
      const ParseResult parsed = ParsePacket(std::span<const std::uint8_t>(rx_.data() + offset, rx_size_ - offset));
      offset += parsed.consumed;
      if (parsed.status == ParseStatus::kIncomplete) break;
      if (parsed.status != ParseStatus::kOk) {
        ++counters_.bad_requests;
        continue;
      }
      const std::size_t request_size = parsed.packet.params.size() + kPacketOverheadBytes;
      Handle(parsed.packet, received_ns, request_size);
    }
    std::memmove(rx_.data(), rx_.data() + offset, rx_size_ - offset);
    rx_size_ -= offset;
    if (rx_size_ == rx_.size()) rx_size_ = 0;
  }
  return true;
}

EmulatedBus::Servo* EmulatedBus::FindServo(std::uint8_t id) {
  for (Servo& servo : servos_) {
    if (servo.id == id) return &servo;
  }
  return nullptr;
}

std::array<double, kSo101Joints> EmulatedBus::CurrentJoints() {
  if (trace_rows_.empty()) {
    const std::int64_t frame = config_.step_per_sync_read
                                   ? step_
                                   : static_cast<std::int64_t>(static_cast<double>(NowNs() - start_ns_) * 1e-9 *
                                                               kSyntheticRateHz);
    return SyntheticLeaderJoints(frame);
  }
  if (config_.step_per_sync_read) return trace_rows_[static_cast<std::size_t>(step_) % trace_rows_.size()];
  const double duration = trace_time_s_.back();
  double t = static_cast<double>(NowNs() - start_ns_) * 1e-9;
  t = duration > 0.0 ? std::fmod(t, duration) : 0.0;
  const auto it = std::upper_bound(trace_time_s_.begin(), trace_time_s_.end(), t);
  const std::size_t row = it == trace_time_s_.begin() ? 0 : static_cast<std::size_t>(it - trace_time_s_.begin()) - 1;
  return trace_rows_[row];
}

void EmulatedBus::RefreshPresentPositions() {
  const std::array<double, kSo101Joints> joints = CurrentJoints();
  for (std::size_t i = 0; i < kSo101Joints; ++i) {
    Servo& servo = servos_[i];
    const int offset = DecodeSignMagnitude(LoadU16(&servo.table[reg::kHomingOffset]), kHomingOffsetSignBit);
    // The servo reports Actual - Homing_Offset, wrapped onto the encoder's 0..4095.
    const int present = ((ActualTicks(i, joints[i]) - offset) % kTicksPerTurn + kTicksPerTurn) % kTicksPerTurn;
    StoreU16(static_cast<std::uint16_t>(present), &servo.table[reg::kPresentPosition]);
  }
}

int EmulatedBus::ActualTicks(std::size_t index, double value) const {
  if (!config_.calibration) return EmulatedActualTicks(index, value);
  // The tick the driver reads back as `value`, in the file's homed frame; the servo reports Actual - Homing_Offset.
  return conversions_[index].ToTicks(value) + motors_[index].homing_offset;
}

void EmulatedBus::SleepUntil(std::int64_t deadline_ns) {
  if (!config_.model_wire_time) return;
  // The last stretch is spun: clock_nanosleep wakes up late by tens of microseconds, sometimes more, and every late
  // reply stretches the modelled wire time (measured: a 30 us margin left reads ~130 us slow at 1 Mbaud).
  constexpr std::int64_t kSpinNs = 150'000;
  std::int64_t now = NowNs();
  if (deadline_ns - now > kSpinNs) {
    const std::int64_t wake = deadline_ns - kSpinNs;
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(wake / 1'000'000'000);
    ts.tv_nsec = static_cast<long>(wake % 1'000'000'000);
    ::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
  }
  while (NowNs() < deadline_ns && !stop_) {
  }
}

void EmulatedBus::Reply(Servo& servo, std::span<const std::uint8_t> data, std::int64_t& bus_ns) {
  const EmulatedFaults& faults = config_.faults;
  // The bus is busy for the return delay and the reply, whether or not it is sent.
  std::size_t size = BuildStatus(servo.id, 0, data, tx_);
  bus_ns += 2'000 * static_cast<std::int64_t>(servo.table[reg::kReturnDelay]) + WireNs(size, config_.baud_rate);
  if (faults.silent_servo_id == servo.id) {
    ++counters_.silent;
    return;
  }
  // Draw every probability every time, so the fault sequence depends on the seed and the reply count only.
  const double draw_drop = uniform_(rng_);
  const double draw_truncate = uniform_(rng_);
  const double draw_wrong_id = uniform_(rng_);
  const double draw_corrupt = uniform_(rng_);
  if (draw_drop < faults.drop_probability) {
    ++counters_.dropped;
    return;
  }
  if (draw_truncate < faults.truncate_probability) {
    ++counters_.truncated;
    size /= 2;
  } else if (draw_wrong_id < faults.wrong_id_probability) {
    ++counters_.wrong_id;
    size = BuildStatus(static_cast<std::uint8_t>(servo.id + kWrongIdShift), 0, data, tx_);
  } else if (draw_corrupt < faults.corrupt_probability) {
    ++counters_.corrupted;
    tx_[size - 1] = static_cast<std::uint8_t>(~tx_[size - 1]);
  }
  SleepUntil(bus_ns);
  // Best effort, like a wire: a full buffer or an absent reader loses the bytes.
  [[maybe_unused]] const ssize_t n = ::write(master_fd_, tx_.data(), size);
  ++counters_.replies;
}

void EmulatedBus::Handle(const Packet& packet, std::int64_t received_ns, std::size_t request_size) {
  ++counters_.requests;
  std::int64_t bus_ns = received_ns + WireNs(request_size, config_.baud_rate);
  const auto instruction = static_cast<Instruction>(packet.code);
  const std::span<const std::uint8_t> params = packet.params;
  auto read_range = [&](Servo& servo, std::size_t address, std::size_t length) {
    if (address + length > servo.table.size()) return;
    if (address < reg::kPresentPosition + 2u && address + length > reg::kPresentPosition) RefreshPresentPositions();
    Reply(servo, std::span<const std::uint8_t>(servo.table.data() + address, length), bus_ns);
  };
  auto write_range = [&](Servo& servo, std::size_t address, std::span<const std::uint8_t> data) {
    if (address + data.size() > servo.table.size()) return false;
    // Read-only registers keep their values (Present_Position is recomputed on every read anyway).
    if (address <= reg::kModelNumber + 1u && address + data.size() > reg::kModelNumber) return true;
    std::copy(data.begin(), data.end(), servo.table.begin() + static_cast<std::ptrdiff_t>(address));
    servo.table[reg::kId] = servo.id;  // renumbering is not emulated
    return true;
  };

  if (packet.id == kBroadcastId) {
    if (instruction == Instruction::kSyncRead && params.size() >= 2) {
      ++counters_.sync_reads;
      const std::uint8_t address = params[0];
      const std::uint8_t length = params[1];
      // Step mode: a SYNC READ of every servo's position starts the next row; a retry of some servos (fewer ids)
      // sees the same row as the read it repeats.
      if (config_.step_per_sync_read && address == reg::kPresentPosition && params.size() - 2 >= kSo101Joints) {
        if (stepped_) ++step_;
        stepped_ = true;
      }
      for (std::size_t k = 2; k < params.size(); ++k) {
        if (Servo* servo = FindServo(params[k])) read_range(*servo, address, length);
      }
    } else if (instruction == Instruction::kSyncWrite && params.size() >= 2) {
      const std::uint8_t address = params[0];
      const std::size_t length = params[1];
      for (std::size_t k = 2; k + 1 + length <= params.size(); k += length + 1) {
        if (Servo* servo = FindServo(params[k])) write_range(*servo, address, params.subspan(k + 1, length));
      }
    } else if (instruction == Instruction::kWrite && params.size() >= 1) {
      for (Servo& servo : servos_) write_range(servo, params[0], params.subspan(1));
    }
    return;  // broadcasts other than SYNC READ get no reply
  }
  Servo* servo = FindServo(packet.id);
  if (servo == nullptr) return;
  switch (instruction) {
    case Instruction::kPing:
      Reply(*servo, {}, bus_ns);
      break;
    case Instruction::kRead:
      if (params.size() == 2) read_range(*servo, params[0], params[1]);
      break;
    case Instruction::kWrite:
    case Instruction::kRegWrite:
      if (params.size() >= 1 && write_range(*servo, params[0], params.subspan(1))) Reply(*servo, {}, bus_ns);
      break;
    case Instruction::kAction:
      break;
    default:
      ++counters_.bad_requests;
      break;
  }
}

}  // namespace tb::feetech
