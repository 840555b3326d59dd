#include "devices/feetech/serial_port.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <utility>

#include "devices/feetech/serial_speed.h"
#include "retarget/core/error.h"

namespace tb::feetech {
namespace {

struct BaudEntry {
  int baud_rate;
  speed_t code;
};

// The standard rates with a termios constant, set through cfsetispeed / cfsetospeed.
constexpr BaudEntry kBaudTable[] = {
    {9600, B9600},       {19200, B19200},     {38400, B38400},     {57600, B57600},     {115200, B115200},
    {230400, B230400},   {460800, B460800},   {500000, B500000},   {576000, B576000},   {921600, B921600},
    {1000000, B1000000}, {1152000, B1152000}, {1500000, B1500000}, {2000000, B2000000},
};

// Rates of Feetech's STS/SMS baud table (LeRobot's STS_SMS_SERIES_BAUDRATE_TABLE: register values 3 and 2) that have
// no termios constant: set through termios2 (serial_speed.h).
constexpr int kTermios2BaudRates[] = {128000, 250000};

bool IsTermios2BaudRate(int baud_rate) {
  return std::find(std::begin(kTermios2BaudRates), std::end(kTermios2BaudRates), baud_rate) !=
         std::end(kTermios2BaudRates);
}

bool FindBaud(int baud_rate, speed_t& code) {
  for (const BaudEntry& entry : kBaudTable) {
    if (entry.baud_rate == baud_rate) {
      code = entry.code;
      return true;
    }
  }
  return false;
}

// ppoll with a timespec: a 1 Mbaud transaction lasts well under a millisecond, so poll()'s millisecond timeout is
// too coarse for its deadlines.
int PollUntil(pollfd& p, std::chrono::steady_clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - std::chrono::steady_clock::now());
  const std::int64_t left_ns = left.count() > 0 ? left.count() : 0;
  timespec timeout{};
  timeout.tv_sec = static_cast<time_t>(left_ns / 1'000'000'000);
  timeout.tv_nsec = static_cast<long>(left_ns % 1'000'000'000);
  return ::ppoll(&p, 1, &timeout, nullptr);
}

std::string OpenErrorMessage(const std::string& path, int error) {
  std::string message = "SerialPort(): cannot open '" + path + "': ";
  switch (error) {
    case ENOENT:
      return message + "no such device (is the adapter plugged in? check `ls /dev/ttyACM* /dev/ttyUSB*`)";
    case EACCES:
    case EPERM:
      return message + "permission denied (add yourself to the dialout group: `sudo usermod -aG dialout $USER`, "
                       "then log in again)";
    case EBUSY:
      return message + "port busy (another program has it open)";
    default:
      return message + std::strerror(error);
  }
}

}  // namespace

std::vector<int> SerialPort::SupportedBaudRates() {
  std::vector<int> rates(std::begin(kTermios2BaudRates), std::end(kTermios2BaudRates));
  for (const BaudEntry& entry : kBaudTable) rates.push_back(entry.baud_rate);
  std::sort(rates.begin(), rates.end());
  return rates;
}

bool SerialPort::IsSupportedBaudRate(int baud_rate) {
  speed_t code;
  return FindBaud(baud_rate, code) || IsTermios2BaudRate(baud_rate);
}

int SerialPort::ReportedBaudRate() const { return fd_ >= 0 ? internal::ReadBaudRateTermios2(fd_) : -1; }

SerialPort::SerialPort(const SerialPortConfig& config) {
  std::string error;
  if (!TryOpen(config, error)) throw Error(error);
}

SerialPort::~SerialPort() { Close(); }

SerialPort::SerialPort(SerialPort&& other) noexcept
    : config_(std::move(other.config_)), fd_(std::exchange(other.fd_, -1)) {}

SerialPort& SerialPort::operator=(SerialPort&& other) noexcept {
  if (this != &other) {
    Close();
    config_ = std::move(other.config_);
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

bool SerialPort::TryOpen(const SerialPortConfig& config, std::string& error) {
  Close();
  config_ = config;
  speed_t speed = B38400;  // a placeholder for the termios2 rates, replaced below
  const bool termios2_rate = IsTermios2BaudRate(config.baud_rate);
  if (!FindBaud(config.baud_rate, speed) && !termios2_rate) {
    std::string rates;
    for (const int rate : SupportedBaudRates()) rates += (rates.empty() ? "" : ", ") + std::to_string(rate);
    error = "SerialPort(): unsupported baud rate " + std::to_string(config.baud_rate) + " for '" + config.path +
            "'; supported: [" + rates + "]";
    return false;
  }
  const int fd = ::open(config.path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    error = OpenErrorMessage(config.path, errno);
    return false;
  }
  auto fail = [&](const std::string& what) {
    error = "SerialPort(): '" + config.path + "': " + what;
    ::close(fd);
    return false;
  };
  if (::isatty(fd) == 0) return fail("not a serial port (not a terminal device)");
  if (config.exclusive) {
    // flock catches a second teleopbench (or anything else that locks); TIOCEXCL stops other plain opens.
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      if (errno == EWOULDBLOCK) return fail("port busy (another program has it open and locked)");
      return fail(std::string("flock failed: ") + std::strerror(errno));
    }
    if (::ioctl(fd, TIOCEXCL) != 0) return fail(std::string("TIOCEXCL failed: ") + std::strerror(errno));
  }
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) return fail(std::string("tcgetattr failed: ") + std::strerror(errno));
  ::cfmakeraw(&tio);
  tio.c_cflag |= (CLOCAL | CREAD);
  tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CSIZE | CRTSCTS);
  tio.c_cflag |= CS8;
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (::cfsetispeed(&tio, speed) != 0 || ::cfsetospeed(&tio, speed) != 0) {
    return fail("unsupported baud rate " + std::to_string(config.baud_rate));
  }
  if (::tcsetattr(fd, TCSANOW, &tio) != 0) {
    return fail("cannot set " + std::to_string(config.baud_rate) + " baud 8N1: " + std::strerror(errno));
  }
  if (termios2_rate) {
    const std::string termios2_error = internal::SetBaudRateTermios2(fd, config.baud_rate);
    if (!termios2_error.empty()) {
      return fail("cannot set " + std::to_string(config.baud_rate) + " baud (termios2): " + termios2_error);
    }
  }
  ::tcflush(fd, TCIOFLUSH);
  fd_ = fd;
  return true;
}

void SerialPort::Close() {
  if (fd_ >= 0) {
    ::close(fd_);  // also releases the flock
    fd_ = -1;
  }
}

IoResult SerialPort::Write(std::span<const std::uint8_t> bytes, std::chrono::steady_clock::time_point deadline) {
  IoResult result;
  if (fd_ < 0) return {IoStatus::kDisconnected, 0};
  while (result.bytes < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + result.bytes, bytes.size() - result.bytes);
    if (n > 0) {
      result.bytes += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN) return {IoStatus::kDisconnected, result.bytes};
    pollfd p{fd_, POLLOUT, 0};
    const int ready = PollUntil(p, deadline);
    if (ready < 0 && errno == EINTR) continue;
    if (ready < 0 || (p.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0) return {IoStatus::kDisconnected, result.bytes};
    if (ready == 0) return {IoStatus::kTimeout, result.bytes};
  }
  return result;
}

IoResult SerialPort::ReadSome(std::span<std::uint8_t> out, std::chrono::steady_clock::time_point deadline) {
  if (fd_ < 0) return {IoStatus::kDisconnected, 0};
  bool hung_up = false;
  while (true) {
    const ssize_t n = ::read(fd_, out.data(), out.size());
    if (n > 0) return {IoStatus::kOk, static_cast<std::size_t>(n)};
    // With VMIN = VTIME = 0 a tty read returns 0, not EAGAIN, when no byte is waiting; a hang-up shows as EIO, or
    // as POLLHUP with nothing left to read.
    if (n < 0 && errno == EINTR) continue;
    if ((n < 0 && errno != EAGAIN) || hung_up) return {IoStatus::kDisconnected, 0};
    if (std::chrono::steady_clock::now() >= deadline) return {IoStatus::kTimeout, 0};
    pollfd p{fd_, POLLIN, 0};
    const int ready = PollUntil(p, deadline);
    if (ready < 0 && errno == EINTR) continue;
    if (ready < 0) return {IoStatus::kDisconnected, 0};
    if (ready == 0) return {IoStatus::kTimeout, 0};
    hung_up = (p.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0;
  }
}

void SerialPort::FlushInput() {
  if (fd_ >= 0) ::tcflush(fd_, TCIFLUSH);
}

}  // namespace tb::feetech
