#pragma once

// Seeded fault and latency injection on a stream of joint samples (issue 4): between the device and the graph,
// and between the graph and the actuators, the closed loop can add a fixed delay, jitter, dropouts and dropout
// bursts, Gaussian noise, and a per-joint offset or sign flip (a mis-calibrated leader).
//
// A FaultyLink is a delay line. Push() offers a sample stamped with the time it was produced; Pop() returns the
// newest sample whose (delayed) release time has come. Jitter never reorders samples: a sample is never released
// before the one produced before it, as on a real serial link. With the same seed and the same inputs, the
// output is bit-identical. Nothing allocates after construction.

#include <cstdint>
#include <random>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace tb::loop {

struct FaultConfig {
  double delay_s = 0.0;                ///< fixed latency added to every sample (s)
  double jitter_s = 0.0;               ///< extra latency, uniform in [0, jitter_s] per sample (s)
  double dropout_probability = 0.0;    ///< each sample is lost with this probability
  double burst_probability = 0.0;      ///< each sample starts a burst of losses with this probability
  int burst_length = 0;                ///< samples lost per burst (including the one that starts it)
  double noise_stddev = 0.0;           ///< Gaussian noise added to every value (rad or m)
  /// A mis-calibration: each value becomes sign · scale · value + offset (then noise).
  std::vector<std::pair<std::string, double>> offsets;  ///< channel -> constant offset added (rad or m)
  std::vector<std::pair<std::string, double>> scales;   ///< channel -> gain (a wrong servo calibration's span)
  std::vector<std::string> sign_flips;                  ///< channels whose sign is inverted
  std::uint64_t seed = 1;

  /// Whether any fault is configured (a link without faults passes samples straight through).
  bool any() const;
  /// @throws std::exception naming the field if a value is negative, not finite, or a probability is above 1.
  void Validate() const;
};

/// Counts of what a link did.
struct FaultCounters {
  std::int64_t pushed = 0;
  std::int64_t delivered = 0;
  std::int64_t dropped = 0;       ///< lost to dropout or bursts
  std::int64_t overwritten = 0;   ///< superseded by a newer sample before release (the reader only sees the newest)
  std::int64_t overflowed = 0;    ///< lost because more samples were in flight than the link holds
};

class FaultyLink {
 public:
  /// `channels` names the values of each sample (joint or action labels), for offsets and sign flips.
  /// `capacity` is the number of samples that may be in flight (delay / sample period, plus margin).
  /// @throws std::exception if the config is invalid or names a channel that does not exist (listing them).
  FaultyLink(FaultConfig config, std::vector<std::string> channels, std::size_t capacity);

  /// Offers a sample produced at `t_ns`. `values` has one entry per channel; `valid` may be empty (all valid).
  void Push(std::int64_t t_ns, std::span<const double> values, std::span<const std::uint8_t> valid = {});

  /// If a sample not seen before has been released by `now_ns`, writes the newest such sample into `values` and
  /// `valid` (one entry per channel) and its production time into `sample_t_ns`, and returns true.
  bool Pop(std::int64_t now_ns, std::span<double> values, std::span<std::uint8_t> valid, std::int64_t& sample_t_ns);

  const FaultCounters& counters() const { return counters_; }
  std::size_t num_channels() const { return channels_.size(); }

 private:
  struct Sample {
    std::int64_t t_ns = 0;
    std::int64_t release_ns = 0;
    std::vector<double> values;
    std::vector<std::uint8_t> valid;
  };

  FaultConfig config_;
  std::vector<std::string> channels_;
  std::vector<double> offsets_;   // per channel
  std::vector<double> scales_;    // per channel
  std::vector<double> signs_;     // per channel: +1 or -1
  std::vector<Sample> ring_;
  std::size_t head_ = 0;  // oldest in flight
  std::size_t size_ = 0;
  std::int64_t last_release_ns_ = INT64_MIN;
  int burst_remaining_ = 0;
  std::mt19937_64 rng_;        // losses and jitter
  std::mt19937_64 noise_rng_;  // noise
  FaultCounters counters_;
};

}  // namespace tb::loop
