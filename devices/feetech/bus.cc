#include "devices/feetech/bus.h"

#include <algorithm>
#include <cstring>

namespace tb::feetech {

const char* ReplyOutcomeName(ReplyOutcome outcome) {
  switch (outcome) {
    case ReplyOutcome::kOk: return "ok";
    case ReplyOutcome::kTimeout: return "timeout";
    case ReplyOutcome::kBadChecksum: return "bad_checksum";
    case ReplyOutcome::kBadLength: return "bad_length";
    case ReplyOutcome::kDisconnected: return "disconnected";
  }
  return "unknown";
}

std::chrono::nanoseconds SyncReadWireTime(std::size_t num_servos, std::size_t data_bytes, int baud_rate,
                                          int return_delay_us) {
  const std::size_t request = kPacketOverheadBytes + 2 + num_servos;
  const std::size_t reply = kPacketOverheadBytes + data_bytes;
  return WireTime(request + num_servos * reply, baud_rate) +
         std::chrono::microseconds(static_cast<std::int64_t>(num_servos) * return_delay_us);
}

ReplyOutcome FeetechBus::Ping(std::uint8_t id) {
  const std::size_t size = BuildPing(id, tx_);
  ReplyOutcome outcome = ReplyOutcome::kTimeout;
  std::uint8_t error_bits = 0;
  const std::uint8_t ids[1] = {id};
  Exchange(size, 0, ids, {}, std::span(&outcome, 1), std::span(&error_bits, 1));
  return outcome;
}

ReplyOutcome FeetechBus::Read(std::uint8_t id, std::uint8_t address, std::span<std::uint8_t> out,
                              std::uint8_t& error_bits) {
  const std::size_t size = BuildRead(id, address, static_cast<std::uint8_t>(out.size()), tx_);
  ReplyOutcome outcome = ReplyOutcome::kTimeout;
  const std::uint8_t ids[1] = {id};
  Exchange(size, static_cast<std::uint8_t>(out.size()), ids, out, std::span(&outcome, 1), std::span(&error_bits, 1));
  return outcome;
}

ReplyOutcome FeetechBus::Write(std::uint8_t id, std::uint8_t address, std::span<const std::uint8_t> data) {
  const std::size_t size = BuildWrite(id, address, data, tx_);
  if (size == 0) return ReplyOutcome::kBadLength;
  ReplyOutcome outcome = ReplyOutcome::kTimeout;
  std::uint8_t error_bits = 0;
  const std::uint8_t ids[1] = {id};
  Exchange(size, 0, ids, {}, std::span(&outcome, 1), std::span(&error_bits, 1));
  return outcome;
}

bool FeetechBus::SyncRead(std::uint8_t address, std::uint8_t length, std::span<const std::uint8_t> ids,
                          std::span<std::uint8_t> data, std::span<ReplyOutcome> outcomes,
                          std::span<std::uint8_t> error_bits) {
  const std::size_t size = BuildSyncRead(address, length, ids, tx_);
  return Exchange(size, length, ids, data, outcomes, error_bits);
}

bool FeetechBus::SyncWrite(std::uint8_t address, std::uint8_t length, std::span<const std::uint8_t> ids,
                           std::span<const std::uint8_t> data) {
  const std::size_t size = BuildSyncWrite(address, length, ids, data, tx_);
  if (size == 0) return false;
  return Exchange(size, 0, {}, {}, {}, {});
}

bool FeetechBus::Exchange(std::size_t request_size, std::uint8_t length, std::span<const std::uint8_t> ids,
                          std::span<std::uint8_t> data, std::span<ReplyOutcome> outcomes,
                          std::span<std::uint8_t> error_bits) {
  const std::size_t n = std::min(ids.size(), kMaxServos);
  for (std::size_t k = 0; k < n; ++k) {
    outcomes[k] = ReplyOutcome::kTimeout;
    error_bits[k] = 0;
  }
  ++counters_.transactions;
  auto disconnected = [&] {
    for (std::size_t k = 0; k < n; ++k) outcomes[k] = ReplyOutcome::kDisconnected;
    rx_size_ = 0;
    return false;
  };
  if (!port_.is_open()) return disconnected();

  // A half-duplex bus: whatever is still in the input buffer belongs to an earlier transaction.
  port_.FlushInput();
  rx_size_ = 0;
  const auto start = std::chrono::steady_clock::now();
  const int baud = port_.baud_rate();
  const auto write_deadline = start + WireTime(request_size, baud) + std::chrono::milliseconds(50);
  const IoResult written = port_.Write(std::span(tx_.data(), request_size), write_deadline);
  if (written.status == IoStatus::kDisconnected) return disconnected();
  if (written.status != IoStatus::kOk) {
    counters_.timeouts += static_cast<std::int64_t>(n);
    return true;
  }
  if (n == 0) return true;

  const std::size_t reply_size = kPacketOverheadBytes + length;
  const auto deadline = start + WireTime(request_size + n * reply_size, baud) +
                        std::chrono::microseconds(static_cast<std::int64_t>(n) * timing_.return_delay_us +
                                                  timing_.reply_timeout_us);
  std::size_t pending = n;
  while (pending > 0) {
    const IoResult got = port_.ReadSome(std::span(rx_.data() + rx_size_, rx_.size() - rx_size_), deadline);
    if (got.status == IoStatus::kDisconnected) return disconnected();
    if (got.status == IoStatus::kTimeout) break;
    rx_size_ += got.bytes;

    std::size_t offset = 0;
    while (pending > 0) {
      const ParseResult parsed = ParsePacket(std::span<const std::uint8_t>(rx_.data() + offset, rx_size_ - offset));
      offset += parsed.consumed;
      if (parsed.status == ParseStatus::kIncomplete) break;
      if (parsed.status == ParseStatus::kBadLength) {
        ++counters_.framing_errors;
        continue;
      }
      // The slot still waiting for this id, if any.
      std::size_t slot = n;
      for (std::size_t k = 0; k < n; ++k) {
        if (ids[k] == parsed.packet.id && outcomes[k] == ReplyOutcome::kTimeout) {
          slot = k;
          break;
        }
      }
      if (parsed.status == ParseStatus::kBadChecksum) {
        ++counters_.checksum_errors;
        // The id byte is probably right: that servo has had its turn and will not answer again.
        if (slot < n) {
          outcomes[slot] = ReplyOutcome::kBadChecksum;
          --pending;
        }
        continue;
      }
      if (slot == n) {
        ++counters_.wrong_id;
        continue;
      }
      if (parsed.packet.params.size() != length) {
        ++counters_.framing_errors;
        outcomes[slot] = ReplyOutcome::kBadLength;
        --pending;
        continue;
      }
      if (length > 0) std::memcpy(data.data() + slot * length, parsed.packet.params.data(), length);
      error_bits[slot] = parsed.packet.code;
      if (parsed.packet.code != 0) ++counters_.status_errors;
      outcomes[slot] = ReplyOutcome::kOk;
      ++counters_.replies_ok;
      --pending;
    }
    // Keep the unparsed tail at the front of the buffer.
    if (offset > 0) {
      std::memmove(rx_.data(), rx_.data() + offset, rx_size_ - offset);
      rx_size_ -= offset;
    }
    if (rx_size_ == rx_.size()) rx_size_ = 0;  // only junk: start over
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (outcomes[k] == ReplyOutcome::kTimeout) ++counters_.timeouts;
  }
  return true;
}

}  // namespace tb::feetech
