#include "sim/loop/faults.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "retarget/core/error.h"

namespace tb::loop {
namespace {

constexpr double kNsPerSecond = 1e9;

void RequireNonNegative(double value, const char* field) {
  TB_THROW_UNLESS(std::isfinite(value) && value >= 0.0, "FaultConfig: ", field, " must be finite and >= 0, got ",
                  value);
}

void RequireProbability(double value, const char* field) {
  TB_THROW_UNLESS(std::isfinite(value) && value >= 0.0 && value <= 1.0, "FaultConfig: ", field,
                  " must be a probability in [0, 1], got ", value);
}

std::int64_t SecondsToNs(double seconds) { return static_cast<std::int64_t>(std::llround(seconds * kNsPerSecond)); }

}  // namespace

bool FaultConfig::any() const {
  return delay_s > 0 || jitter_s > 0 || dropout_probability > 0 || burst_probability > 0 || noise_stddev > 0 ||
         !offsets.empty() || !scales.empty() || !sign_flips.empty();
}

void FaultConfig::Validate() const {
  RequireNonNegative(delay_s, "delay_s");
  RequireNonNegative(jitter_s, "jitter_s");
  RequireProbability(dropout_probability, "dropout_probability");
  RequireProbability(burst_probability, "burst_probability");
  TB_THROW_UNLESS(burst_length >= 0, "FaultConfig: burst_length must be >= 0, got ", burst_length);
  TB_THROW_UNLESS(burst_probability == 0.0 || burst_length > 0,
                  "FaultConfig: burst_probability is set but burst_length is 0");
  RequireNonNegative(noise_stddev, "noise_stddev");
  for (const auto& [channel, offset] : offsets) {
    TB_THROW_UNLESS(std::isfinite(offset), "FaultConfig: offset of '", channel, "' is not finite");
  }
  for (const auto& [channel, scale] : scales) {
    TB_THROW_UNLESS(std::isfinite(scale), "FaultConfig: scale of '", channel, "' is not finite");
  }
}

FaultyLink::FaultyLink(FaultConfig config, std::vector<std::string> channels, std::size_t capacity)
    : config_(std::move(config)),
      channels_(std::move(channels)),
      offsets_(channels_.size(), 0.0),
      scales_(channels_.size(), 1.0),
      signs_(channels_.size(), 1.0),
      ring_(std::max<std::size_t>(capacity, 1)),
      rng_(config_.seed),
      noise_rng_(config_.seed ^ 0x9e3779b97f4a7c15ULL) {
  config_.Validate();
  auto index_of = [this](const std::string& channel, const char* what) {
    auto it = std::find(channels_.begin(), channels_.end(), channel);
    TB_THROW_UNLESS(it != channels_.end(), "FaultyLink(): ", what, " names '", channel,
                    "', which is not a channel; the channels are ", FormatNameList(channels_));
    return static_cast<std::size_t>(it - channels_.begin());
  };
  for (const auto& [channel, offset] : config_.offsets) offsets_[index_of(channel, "an offset")] += offset;
  for (const auto& [channel, scale] : config_.scales) scales_[index_of(channel, "a scale")] *= scale;
  for (const std::string& channel : config_.sign_flips) signs_[index_of(channel, "a sign flip")] = -1.0;
  for (Sample& sample : ring_) {
    sample.values.assign(channels_.size(), 0.0);
    sample.valid.assign(channels_.size(), 1);
  }
}

void FaultyLink::Push(std::int64_t t_ns, std::span<const double> values, std::span<const std::uint8_t> valid) {
  TB_DEMAND(values.size() == channels_.size() && (valid.empty() || valid.size() == channels_.size()));
  ++counters_.pushed;
  // Three draws for every sample, used or not, from a generator of their own: turning one fault on or off (or the
  // noise, which has its own generator) never shifts the random sequence of the others.
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double dropout_draw = unit(rng_);
  const double burst_draw = unit(rng_);
  const double jitter_draw = unit(rng_);

  bool lost = false;
  if (burst_remaining_ > 0) {
    --burst_remaining_;
    lost = true;
  } else if (burst_draw < config_.burst_probability) {
    burst_remaining_ = config_.burst_length - 1;
    lost = true;
  }
  if (dropout_draw < config_.dropout_probability) lost = true;

  std::normal_distribution<double> noise(0.0, 1.0);
  Sample* slot = nullptr;
  if (!lost) {
    if (size_ == ring_.size()) {  // full: the oldest in-flight sample is lost
      head_ = (head_ + 1) % ring_.size();
      --size_;
      ++counters_.overflowed;
    }
    slot = &ring_[(head_ + size_) % ring_.size()];
    ++size_;
    slot->t_ns = t_ns;
    const std::int64_t release =
        t_ns + SecondsToNs(config_.delay_s) + SecondsToNs(config_.jitter_s * jitter_draw);
    slot->release_ns = std::max(release, last_release_ns_);  // jitter never reorders
    last_release_ns_ = slot->release_ns;
  } else {
    ++counters_.dropped;
  }
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    const double n = config_.noise_stddev > 0.0 ? config_.noise_stddev * noise(noise_rng_) : 0.0;
    if (slot != nullptr) {
      slot->values[i] = signs_[i] * scales_[i] * values[i] + offsets_[i] + n;
      slot->valid[i] = valid.empty() ? 1 : valid[i];
    }
  }
}

bool FaultyLink::Pop(std::int64_t now_ns, std::span<double> values, std::span<std::uint8_t> valid,
                     std::int64_t& sample_t_ns) {
  TB_DEMAND(values.size() == channels_.size() && valid.size() == channels_.size());
  const Sample* newest = nullptr;
  while (size_ > 0 && ring_[head_].release_ns <= now_ns) {
    if (newest != nullptr) ++counters_.overwritten;
    newest = &ring_[head_];
    head_ = (head_ + 1) % ring_.size();
    --size_;
  }
  if (newest == nullptr) return false;
  std::copy(newest->values.begin(), newest->values.end(), values.begin());
  std::copy(newest->valid.begin(), newest->valid.end(), valid.begin());
  sample_t_ns = newest->t_ns;
  ++counters_.delivered;
  return true;
}

}  // namespace tb::loop
