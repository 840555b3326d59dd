#pragma once

// XR tracker samples as FlatBuffers in Isaac Teleop's record layouts (devices/mcap/xr_{head,hand,controller,
// pedals}.fbs, written from NVIDIA/IsaacTeleop:src/core/schema/fbs/), the MCAP payloads of the XR topics (see
// devices/mcap/xr_recorder.h for the topic names). A message is the record root with no file identifier and no
// size prefix; an absent sample (present == false) is a record with the timestamp alone, as upstream's
// pack_record() writes an inactive device (NVIDIA/IsaacTeleop@02e759da:src/core/mcap/cpp/inc/mcap/
// tracker_channels.hpp).

#include <cstdint>
#include <memory>
#include <span>
#include <string_view>

#include "devices/xr_samples.h"

namespace tb::mcap {

// Schema names: upstream's RecordT::GetFullyQualifiedName(), which its replay matches the recorded schema against
// (NVIDIA/IsaacTeleop@132edfd4:src/core/mcap/cpp/inc/mcap/recording_traits.hpp).
inline constexpr std::string_view kHeadSchemaName = "core.HeadPoseRecord";
inline constexpr std::string_view kHandSchemaName = "core.HandPoseRecord";
inline constexpr std::string_view kControllerSchemaName = "core.ControllerSnapshotRecord";
inline constexpr std::string_view kPedalSchemaName = "core.Generic3AxisPedalOutputRecord";

/// The binary FlatBuffers schemas (.bfbs, reflection.Schema) of the record types: MCAP Schema records' data.
std::span<const std::uint8_t> HeadBinarySchema();
std::span<const std::uint8_t> HandBinarySchema();
std::span<const std::uint8_t> ControllerBinarySchema();
std::span<const std::uint8_t> PedalBinarySchema();

/// Encodes samples into one reused FlatBufferBuilder: no allocation per sample once the builder has grown. Each
/// returned span is valid until the next Encode call.
class XrEncoder {
 public:
  XrEncoder();
  ~XrEncoder();
  XrEncoder(const XrEncoder&) = delete;
  XrEncoder& operator=(const XrEncoder&) = delete;

  std::span<const std::uint8_t> Encode(const devices::HeadSample& sample);
  std::span<const std::uint8_t> Encode(const devices::HandSample& sample);
  std::span<const std::uint8_t> Encode(const devices::ControllerSample& sample);
  std::span<const std::uint8_t> Encode(const devices::PedalSample& sample);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Verify and decode one record into `sample` (every field overwritten). sample.present is false for a record
/// without data; a record without a timestamp decodes to zero times. No allocation, except to realign a
/// misaligned payload into a scratch buffer that only grows (as DecodeJointStateRecord does).
/// @throws tb::Error naming the record type if the buffer fails FlatBuffers verification, or naming the field if
/// the data table lacks a field upstream always writes (a pose, the joints, the inputs).
void DecodeHeadRecord(std::span<const std::uint8_t> data, devices::HeadSample& sample);
void DecodeHandRecord(std::span<const std::uint8_t> data, devices::HandSample& sample);
void DecodeControllerRecord(std::span<const std::uint8_t> data, devices::ControllerSample& sample);
void DecodePedalRecord(std::span<const std::uint8_t> data, devices::PedalSample& sample);

}  // namespace tb::mcap
