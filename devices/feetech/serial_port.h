#pragma once

// A POSIX serial port for a half-duplex servo bus: raw 8N1, no flow control, non-blocking with poll() timeouts,
// opened exclusively (TIOCEXCL and flock), so two programs never share one bus.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace tb::feetech {

/// The outcome of one Read/Write call on the port.
enum class IoStatus : std::uint8_t {
  kOk,           ///< some bytes moved
  kTimeout,      ///< the deadline passed first
  kDisconnected  ///< the device went away (EIO, hang-up); the port is unusable until reopened
};

struct IoResult {
  IoStatus status = IoStatus::kOk;
  std::size_t bytes = 0;
};

struct SerialPortConfig {
  std::string path;                ///< e.g. /dev/ttyACM0, or a symlink to a pseudo-terminal
  int baud_rate = 1'000'000;       ///< one of SupportedBaudRates(); 1 Mbaud is the STS3215 factory default
  bool exclusive = true;           ///< TIOCEXCL + flock(LOCK_EX | LOCK_NB)
};

class SerialPort {
 public:
  SerialPort() = default;
  /// Opens and configures the port. @throws std::exception whose message names the port if it is missing,
  /// permission is denied (hint: the dialout group), it is busy (another process holds it), it is not a terminal,
  /// or the baud rate is unsupported.
  explicit SerialPort(const SerialPortConfig& config);
  ~SerialPort();
  SerialPort(SerialPort&& other) noexcept;
  SerialPort& operator=(SerialPort&& other) noexcept;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  /// As the constructor, but reports failure through `error` instead of throwing (for reconnecting inside a
  /// device's Read, which never throws). Closes any open port first. @return true on success.
  bool TryOpen(const SerialPortConfig& config, std::string& error);
  void Close();
  bool is_open() const { return fd_ >= 0; }

  const std::string& path() const { return config_.path; }
  int baud_rate() const { return config_.baud_rate; }
  int fd() const { return fd_; }

  /// Writes all of `bytes`, waiting for the port to accept them until `deadline`. Never throws.
  IoResult Write(std::span<const std::uint8_t> bytes, std::chrono::steady_clock::time_point deadline);
  /// Reads what is available into `out`, waiting until `deadline` for at least one byte. Never throws.
  IoResult ReadSome(std::span<std::uint8_t> out, std::chrono::steady_clock::time_point deadline);
  /// Drops received bytes not yet read (stale or late replies). Never throws.
  void FlushInput();

  /// The speed the kernel reports for the open port (TCGETS2's output speed; a driver may round a rate it cannot
  /// make exactly), or -1 if the port is closed or the speed cannot be read. Never throws.
  int ReportedBaudRate() const;

  /// Baud rates this build can set, ascending: the termios Bxxxx constants of the platform, and Feetech's 128000
  /// and 250000 through termios2 (BOTHER).
  static std::vector<int> SupportedBaudRates();
  static bool IsSupportedBaudRate(int baud_rate);

 private:
  SerialPortConfig config_;
  int fd_ = -1;
};

}  // namespace tb::feetech
