#pragma once

// Little-endian serialization primitives of MCAP (the "Serialization" section of https://mcap.dev/spec): fixed-width
// integers, u32-prefixed strings, length-prefixed byte ranges. Internal to devices/mcap.

#include <cstdint>
#include <cstring>
#include <span>
#include <string_view>
#include <vector>

namespace tb::mcap::internal {

template <typename T>
void PutLe(std::vector<std::uint8_t>& out, T value) {
  for (std::size_t i = 0; i < sizeof(T); ++i) out.push_back(static_cast<std::uint8_t>(value >> (8 * i)));
}

// resize + memcpy rather than insert(): GCC 12 reports a false -Wstringop-overflow for insert() at -O3.
inline void PutBytes(std::vector<std::uint8_t>& out, std::span<const std::uint8_t> bytes) {
  if (bytes.empty()) return;
  const std::size_t at = out.size();
  out.resize(at + bytes.size());
  std::memcpy(out.data() + at, bytes.data(), bytes.size());
}

inline void PutString(std::vector<std::uint8_t>& out, std::string_view text) {
  PutLe<std::uint32_t>(out, static_cast<std::uint32_t>(text.size()));
  PutBytes(out, std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
}

/// Overwrites a u64 at `at` (used to patch a record's length once its content is known).
inline void PatchU64(std::vector<std::uint8_t>& out, std::size_t at, std::uint64_t value) {
  for (std::size_t i = 0; i < 8; ++i) out[at + i] = static_cast<std::uint8_t>(value >> (8 * i));
}

/// Starts a record: writes the opcode and a placeholder length; returns where the content begins.
inline std::size_t BeginRecord(std::vector<std::uint8_t>& out, std::uint8_t opcode) {
  out.push_back(opcode);
  PutLe<std::uint64_t>(out, 0);
  return out.size();
}

/// Ends the record begun at `content_start` by patching its length.
inline void EndRecord(std::vector<std::uint8_t>& out, std::size_t content_start) {
  PatchU64(out, content_start - 8, out.size() - content_start);
}

/// A bounds-checked reader over one record's content. Every getter returns false instead of reading past the end,
/// so a malformed length never reads outside the file.
class Cursor {
 public:
  explicit Cursor(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}

  template <typename T>
  bool Get(T& value) {
    if (remaining() < sizeof(T)) return false;
    T v = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) v = static_cast<T>(v | (static_cast<T>(bytes_[at_ + i]) << (8 * i)));
    value = v;
    at_ += sizeof(T);
    return true;
  }
  bool GetString(std::string_view& text) {
    std::uint32_t size = 0;
    if (!Get(size) || remaining() < size) return false;
    text = std::string_view(reinterpret_cast<const char*>(bytes_.data() + at_), size);
    at_ += size;
    return true;
  }
  /// Bytes prefixed by a u32 (LengthT = uint32_t) or u64 length.
  template <typename LengthT>
  bool GetPrefixed(std::span<const std::uint8_t>& bytes) {
    LengthT size = 0;
    if (!Get(size) || remaining() < size) return false;
    bytes = bytes_.subspan(at_, static_cast<std::size_t>(size));
    at_ += static_cast<std::size_t>(size);
    return true;
  }
  std::span<const std::uint8_t> Rest() const { return bytes_.subspan(at_); }
  std::size_t remaining() const { return bytes_.size() - at_; }
  std::size_t position() const { return at_; }

 private:
  std::span<const std::uint8_t> bytes_;
  std::size_t at_ = 0;
};

}  // namespace tb::mcap::internal
