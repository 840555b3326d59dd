// The Feetech codec against known byte vectors: SMS/STS protocol-0 packets in the layout of Feetech's scservo_sdk,
// with checksums worked out by hand, and the STS sign-magnitude encodings (sign bit 11 for Homing_Offset, 15 for
// positions) as LeRobot implements them (huggingface/lerobot@7427f318:src/lerobot/motors/).

#include "devices/feetech/protocol.h"

#include <array>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"

namespace tb::feetech {
namespace {

using Bytes = std::vector<std::uint8_t>;

template <typename Build>
Bytes Built(Build&& build) {
  std::array<std::uint8_t, kMaxPacketBytes> buffer{};
  const std::size_t size = build(std::span<std::uint8_t>(buffer));
  return Bytes(buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(size));
}

TEST(FeetechProtocolTest, BuildsTheReferencePackets) {
  EXPECT_EQ(Built([](auto out) { return BuildPing(1, out); }), (Bytes{0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB}));
  EXPECT_EQ(Built([](auto out) { return BuildRead(1, reg::kPresentPosition, 2, out); }),
            (Bytes{0xFF, 0xFF, 0x01, 0x04, 0x02, 0x38, 0x02, 0xBE}));
  EXPECT_EQ(Built([](auto out) { return BuildRead(1, reg::kHomingOffset, 2, out); }),
            (Bytes{0xFF, 0xFF, 0x01, 0x04, 0x02, 0x1F, 0x02, 0xD7}));
  EXPECT_EQ(Built([](auto out) { return BuildRead(1, reg::kModelNumber, 2, out); }),
            (Bytes{0xFF, 0xFF, 0x01, 0x04, 0x02, 0x03, 0x02, 0xF3}));
  const std::uint8_t zero[1] = {0};
  EXPECT_EQ(Built([&](auto out) { return BuildWrite(1, reg::kTorqueEnable, zero, out); }),
            (Bytes{0xFF, 0xFF, 0x01, 0x04, 0x03, 0x28, 0x00, 0xCF}));
  EXPECT_EQ(Built([&](auto out) { return BuildWrite(1, reg::kLock, zero, out); }),
            (Bytes{0xFF, 0xFF, 0x01, 0x04, 0x03, 0x37, 0x00, 0xC0}));
  const std::uint8_t ids[6] = {1, 2, 3, 4, 5, 6};
  EXPECT_EQ(Built([&](auto out) { return BuildSyncRead(reg::kPresentPosition, 2, ids, out); }),
            (Bytes{0xFF, 0xFF, 0xFE, 0x0A, 0x82, 0x38, 0x02, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x26}));
  const std::uint8_t two_ids[2] = {1, 2};
  const std::uint8_t goals[4] = {0x00, 0x08, 0xE8, 0x03};  // 2048, 1000
  EXPECT_EQ(Built([&](auto out) { return BuildSyncWrite(reg::kGoalPosition, 2, two_ids, goals, out); }),
            (Bytes{0xFF, 0xFF, 0xFE, 0x0A, 0x83, 0x2A, 0x02, 0x01, 0x00, 0x08, 0x02, 0xE8, 0x03, 0x52}));
  const std::uint8_t ticks_2048[2] = {0x00, 0x08};
  EXPECT_EQ(Built([&](auto out) { return BuildStatus(1, 0, ticks_2048, out); }),
            (Bytes{0xFF, 0xFF, 0x01, 0x04, 0x00, 0x00, 0x08, 0xF2}));
  EXPECT_EQ(Built([](auto out) { return BuildStatus(1, 0, {}, out); }), (Bytes{0xFF, 0xFF, 0x01, 0x02, 0x00, 0xFC}));
}

TEST(FeetechProtocolTest, BuildReportsABufferTooSmall) {
  std::array<std::uint8_t, 5> small{};
  EXPECT_EQ(BuildPing(1, small), 0u);
  const std::uint8_t ids[2] = {1, 2};
  const std::uint8_t wrong_size[3] = {0, 0, 0};
  std::array<std::uint8_t, 64> buffer{};
  EXPECT_EQ(BuildSyncWrite(reg::kGoalPosition, 2, ids, wrong_size, buffer), 0u);
}

TEST(FeetechProtocolTest, ParsesAStatusReply) {
  const Bytes reply = {0xFF, 0xFF, 0x01, 0x04, 0x00, 0x00, 0x08, 0xF2};
  const ParseResult parsed = ParsePacket(reply);
  ASSERT_EQ(parsed.status, ParseStatus::kOk);
  EXPECT_EQ(parsed.consumed, reply.size());
  EXPECT_EQ(parsed.packet.id, 1);
  EXPECT_EQ(parsed.packet.code, 0);
  ASSERT_EQ(parsed.packet.params.size(), 2u);
  EXPECT_EQ(LoadU16(parsed.packet.params.data()), 2048);
}

TEST(FeetechProtocolTest, SkipsJunkAndExtraHeaderBytes) {
  const Bytes bytes = {0x12, 0xFF, 0x00, 0xFF, 0xFF, 0xFF, 0x01, 0x02, 0x00, 0xFC};
  const ParseResult parsed = ParsePacket(bytes);
  ASSERT_EQ(parsed.status, ParseStatus::kOk);
  EXPECT_EQ(parsed.consumed, bytes.size());
  EXPECT_EQ(parsed.packet.id, 1);
  EXPECT_TRUE(parsed.packet.params.empty());
}

TEST(FeetechProtocolTest, IncompleteKeepsThePartialPacket) {
  const Bytes bytes = {0x00, 0x00, 0xFF, 0xFF, 0x01, 0x04, 0x00};
  const ParseResult parsed = ParsePacket(bytes);
  EXPECT_EQ(parsed.status, ParseStatus::kIncomplete);
  EXPECT_EQ(parsed.consumed, 2u);  // the junk only
  const Bytes lone_ff = {0x10, 0xFF};
  EXPECT_EQ(ParsePacket(lone_ff).consumed, 1u);
}

TEST(FeetechProtocolTest, BadChecksumDropsOneByteSoTheNextPacketIsFound) {
  // A truncated reply (id 1, first half only) followed by a complete one (id 2).
  const Bytes bytes = {0xFF, 0xFF, 0x01, 0x04, 0xFF, 0xFF, 0x02, 0x04, 0x00, 0x00, 0x08, 0xF1};
  ParseResult parsed = ParsePacket(bytes);
  EXPECT_EQ(parsed.status, ParseStatus::kBadChecksum);
  EXPECT_EQ(parsed.packet.id, 1);
  EXPECT_EQ(parsed.consumed, 1u);
  std::size_t offset = parsed.consumed;
  parsed = ParsePacket(std::span(bytes).subspan(offset));
  ASSERT_EQ(parsed.status, ParseStatus::kOk);
  EXPECT_EQ(parsed.packet.id, 2);
  EXPECT_EQ(offset + parsed.consumed, bytes.size());
}

TEST(FeetechProtocolTest, RejectsImpossibleLengths) {
  const Bytes too_short = {0xFF, 0xFF, 0x01, 0x01, 0x00, 0x00};
  EXPECT_EQ(ParsePacket(too_short).status, ParseStatus::kBadLength);
  const Bytes too_long = {0xFF, 0xFF, 0x01, 0xFA, 0x00};
  EXPECT_EQ(ParsePacket(too_long).status, ParseStatus::kBadLength);
}

TEST(FeetechProtocolTest, ChecksumMatchesTheReference) {
  const std::uint8_t body[] = {0x01, 0x04, 0x02, 0x38, 0x02};
  EXPECT_EQ(Checksum(body), 0xBE);
}

TEST(FeetechProtocolTest, SignMagnitude) {
  EXPECT_EQ(DecodeSignMagnitude(0x0864, kHomingOffsetSignBit), -100);
  EXPECT_EQ(DecodeSignMagnitude(0x07FF, kHomingOffsetSignBit), 2047);
  EXPECT_EQ(DecodeSignMagnitude(0x8005, kPositionSignBit), -5);
  EXPECT_EQ(DecodeSignMagnitude(2048, kPositionSignBit), 2048);
  EXPECT_EQ(EncodeSignMagnitude(-100, kHomingOffsetSignBit), 0x0864);
  EXPECT_EQ(EncodeSignMagnitude(-5, kPositionSignBit), 0x8005);
  EXPECT_EQ(EncodeSignMagnitude(2047, kHomingOffsetSignBit), 0x07FF);
  for (int v = -2047; v <= 2047; v += 89) {
    EXPECT_EQ(DecodeSignMagnitude(EncodeSignMagnitude(v, kHomingOffsetSignBit), kHomingOffsetSignBit), v);
  }
  EXPECT_THAT([] { EncodeSignMagnitude(2048, kHomingOffsetSignBit); },
              testing::ThrowsMessage<tb::Error>(testing::HasSubstr("exceeds 2047")));
}

TEST(FeetechProtocolTest, DescribesStatusErrorBits) {
  EXPECT_EQ(DescribeStatusError(0), "none");
  EXPECT_EQ(DescribeStatusError(status_bit::kVoltage | status_bit::kOverload), "voltage|overload");
  EXPECT_EQ(DescribeStatusError(status_bit::kAngle | status_bit::kOverheat | status_bit::kOverCurrent),
            "angle|overheat|over_current");
}

}  // namespace
}  // namespace tb::feetech
