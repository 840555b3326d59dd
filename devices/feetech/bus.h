#pragma once

// Transactions on a Feetech STS/SMS bus over a SerialPort: send one instruction, collect the status packets it
// asks for. Replies are matched by responder id (not by position), a late or corrupted reply affects only its own
// servo, and nothing here throws or allocates after construction.

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>

#include "devices/feetech/protocol.h"
#include "devices/feetech/serial_port.h"

namespace tb::feetech {

/// What happened to one expected reply.
enum class ReplyOutcome : std::uint8_t {
  kOk,            ///< a valid status packet with the expected data length
  kTimeout,       ///< nothing (or only part of a packet) arrived before the deadline
  kBadChecksum,   ///< a packet with this id arrived, but its checksum was wrong
  kBadLength,     ///< a valid packet with this id, but not the expected number of data bytes
  kDisconnected,  ///< the port went away
};
const char* ReplyOutcomeName(ReplyOutcome outcome);

/// Bus-level counters over the bus's lifetime.
struct BusCounters {
  std::int64_t transactions = 0;
  std::int64_t replies_ok = 0;
  std::int64_t timeouts = 0;         ///< expected replies that never came
  std::int64_t checksum_errors = 0;  ///< packets with a bad checksum (any id)
  std::int64_t framing_errors = 0;   ///< headers with an impossible length, data of the wrong size
  std::int64_t wrong_id = 0;         ///< valid packets from an id that was not asked (or answered twice)
  std::int64_t status_errors = 0;    ///< replies whose ERR byte was non-zero (data still used)
};

struct BusTiming {
  /// The servos' Return_Delay_Time in microseconds (LeRobot configures 0; the factory value is 500).
  int return_delay_us = 0;
  /// Slack added to a transaction's wire time before its missing replies count as timeouts. USB adapters add
  /// latency on top of the wire time (often about 1 ms), so the default is generous.
  int reply_timeout_us = 5000;
};

/// Wire time of `bytes` bytes at `baud_rate` baud, 8N1 (10 bits per byte).
inline std::chrono::nanoseconds WireTime(std::size_t bytes, int baud_rate) {
  return std::chrono::nanoseconds(static_cast<std::int64_t>(bytes) * 10 * 1'000'000'000 / baud_rate);
}

/// Wire time of one SYNC READ of `data_bytes` from `num_servos` servos: the request, then every reply with its
/// return delay. The read-rate limit of the bus is the inverse.
std::chrono::nanoseconds SyncReadWireTime(std::size_t num_servos, std::size_t data_bytes, int baud_rate,
                                          int return_delay_us);

class FeetechBus {
 public:
  /// The most servos one transaction addresses.
  static constexpr std::size_t kMaxServos = 32;

  /// `port` must outlive the bus; it may be closed and reopened in between.
  FeetechBus(SerialPort& port, BusTiming timing) : port_(port), timing_(timing) {}

  /// PING `id`. @return the reply outcome.
  ReplyOutcome Ping(std::uint8_t id);
  /// READ `out.size()` bytes at `address` of `id` into `out`; `error_bits` receives the ERR byte.
  ReplyOutcome Read(std::uint8_t id, std::uint8_t address, std::span<std::uint8_t> out, std::uint8_t& error_bits);
  /// WRITE `data` at `address` of `id`, waiting for its status reply.
  ReplyOutcome Write(std::uint8_t id, std::uint8_t address, std::span<const std::uint8_t> data);
  /// SYNC READ `length` bytes at `address` from each of `ids`: servo k's bytes go to data[k * length ...] and its
  /// outcome to outcomes[k] (error bits to error_bits[k]). @pre ids.size() <= kMaxServos, the spans are that long.
  /// @return false if the port went away (every outcome is then kDisconnected).
  bool SyncRead(std::uint8_t address, std::uint8_t length, std::span<const std::uint8_t> ids,
                std::span<std::uint8_t> data, std::span<ReplyOutcome> outcomes, std::span<std::uint8_t> error_bits);
  /// SYNC WRITE (no replies). @return false if the port went away or the packet does not fit.
  bool SyncWrite(std::uint8_t address, std::uint8_t length, std::span<const std::uint8_t> ids,
                 std::span<const std::uint8_t> data);

  const BusCounters& counters() const { return counters_; }
  const BusTiming& timing() const { return timing_; }
  SerialPort& port() { return port_; }

 private:
  // Sends tx_[0, request_size) and collects one reply per id in `ids`, each with `length` data bytes.
  bool Exchange(std::size_t request_size, std::uint8_t length, std::span<const std::uint8_t> ids,
                std::span<std::uint8_t> data, std::span<ReplyOutcome> outcomes, std::span<std::uint8_t> error_bits);

  SerialPort& port_;
  BusTiming timing_;
  BusCounters counters_;
  std::array<std::uint8_t, kMaxPacketBytes> tx_{};
  std::array<std::uint8_t, 1024> rx_{};
  std::size_t rx_size_ = 0;
};

}  // namespace tb::feetech
