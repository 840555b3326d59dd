#pragma once

// Plain samples of Isaac Teleop's XR trackers -- motion controllers, hands, head and the generic 3-axis foot
// pedal -- as recorded to and replayed from MCAP (devices/mcap/xr_codec.h, devices/replay/xr_trace.h). They mirror
// the record layouts of NVIDIA/IsaacTeleop:src/core/schema/fbs/{controller,hand,head,pedals}.fbs field for field,
// in float like the FlatBuffers, so a round trip is exact. Positions are metres, orientations unit quaternions
// (x, y, z, w), in the OpenXR reference space the trackers report in.
//
// Every sample has `present`: upstream's record carries its payload table only while the device is active; an
// inactive device is recorded as a record holding the timestamp alone, which decodes to present == false.

#include <array>
#include <cstddef>
#include <cstdint>

namespace tb::devices {

/// Isaac Teleop's DeviceDataTimestamp (NVIDIA/IsaacTeleop:src/core/schema/fbs/timestamp.fbs), in ns.
struct XrTimestamp {
  std::int64_t available_ns = 0;   ///< CLOCK_MONOTONIC when the sample reached the host; the MCAP log time
  std::int64_t sample_ns = 0;      ///< CLOCK_MONOTONIC when the device sampled
  std::int64_t raw_device_ns = 0;  ///< the device's own clock

  bool operator==(const XrTimestamp&) const = default;
};

/// A pose with its validity flag (upstream's ControllerPose, HandJointPose.pose/is_valid, HeadPose.pose/is_valid).
struct XrPose {
  std::array<float, 3> position{};                        ///< m
  std::array<float, 4> orientation_xyzw{0.f, 0.f, 0.f, 1.f};  ///< unit quaternion
  bool valid = false;

  bool operator==(const XrPose&) const = default;
};

enum class Side : std::uint8_t { kLeft, kRight };

inline constexpr const char* SideName(Side side) { return side == Side::kLeft ? "left" : "right"; }

/// core.ControllerSnapshot: grip and aim poses, buttons and axes.
struct ControllerSample {
  bool present = false;  ///< false: the controller was inactive (the record has no data)
  XrTimestamp timestamp;
  XrPose grip;  ///< the physical controller
  XrPose aim;   ///< where it points
  float trigger = 0.f;       ///< trigger_value, 0 .. 1
  float squeeze = 0.f;       ///< squeeze_value, 0 .. 1
  float thumbstick_x = 0.f;  ///< -1 .. 1
  float thumbstick_y = 0.f;  ///< -1 .. 1
  bool primary_click = false;    ///< A / X
  bool secondary_click = false;  ///< B / Y
  bool thumbstick_click = false;
  bool menu_click = false;

  bool operator==(const ControllerSample&) const = default;
};

/// XR_EXT_hand_tracking joint count and order (XrHandJointEXT; upstream's core.HandJoint).
inline constexpr std::size_t kHandJointCount = 26;

enum class HandJoint : std::uint8_t {
  kPalm = 0, kWrist = 1,
  kThumbMetacarpal = 2, kThumbProximal = 3, kThumbDistal = 4, kThumbTip = 5,
  kIndexMetacarpal = 6, kIndexProximal = 7, kIndexIntermediate = 8, kIndexDistal = 9, kIndexTip = 10,
  kMiddleMetacarpal = 11, kMiddleProximal = 12, kMiddleIntermediate = 13, kMiddleDistal = 14, kMiddleTip = 15,
  kRingMetacarpal = 16, kRingProximal = 17, kRingIntermediate = 18, kRingDistal = 19, kRingTip = 20,
  kLittleMetacarpal = 21, kLittleProximal = 22, kLittleIntermediate = 23, kLittleDistal = 24, kLittleTip = 25,
};

/// core.HandJointPose.
struct HandJointSample {
  XrPose pose;
  float radius = 0.f;  ///< m, XrHandJointLocationEXT::radius

  bool operator==(const HandJointSample&) const = default;
};

/// core.HandPose: 26 joints, indexed by HandJoint.
struct HandSample {
  bool present = false;  ///< false: the hand was not tracked (the record has no data)
  XrTimestamp timestamp;
  std::array<HandJointSample, kHandJointCount> joints{};

  bool operator==(const HandSample&) const = default;

  HandJointSample& operator[](HandJoint joint) { return joints[static_cast<std::size_t>(joint)]; }
  const HandJointSample& operator[](HandJoint joint) const { return joints[static_cast<std::size_t>(joint)]; }
};

/// core.HeadPose: `pose.valid` is upstream's is_valid.
struct HeadSample {
  bool present = false;  ///< false: the head tracker was inactive (the record has no data)
  XrTimestamp timestamp;
  XrPose pose;
  bool is_tracked = false;  ///< actively tracked, not inferred

  bool operator==(const HeadSample&) const = default;
};

/// core.Generic3AxisPedalOutput: joystick axes 0, 1, 2 normalised to -1 .. 1.
struct PedalSample {
  bool present = false;  ///< false: the pedal device was inactive (the record has no data)
  XrTimestamp timestamp;
  float left_pedal = 0.f;
  float right_pedal = 0.f;
  float rudder = 0.f;

  bool operator==(const PedalSample&) const = default;
};

}  // namespace tb::devices
