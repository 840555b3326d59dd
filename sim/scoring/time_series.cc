#include "sim/scoring/time_series.h"

#include <algorithm>
#include <cmath>

#include "retarget/core/error.h"

namespace tb::scoring {
namespace internal {

void CheckNotEmpty(std::string_view caller, std::string_view what, std::size_t size) {
  TB_THROW_UNLESS(size > 0, caller, "(): ", what, " is empty; expected at least one sample");
}

void CheckSameLength(std::string_view caller, std::string_view what_a, std::size_t size_a, std::string_view what_b,
                     std::size_t size_b) {
  TB_THROW_UNLESS(size_a == size_b, caller, "(): ", what_a, " has ", size_a, " samples but ", what_b, " has ", size_b,
                  "; expected the same length");
}

void CheckFinite(std::string_view caller, std::string_view what, std::span<const double> values) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    TB_THROW_UNLESS(std::isfinite(values[i]), caller, "(): ", what, "[", i, "] is ", values[i],
                    "; samples must be finite");
  }
}

void CheckTimestamps(std::string_view caller, std::span<const std::int64_t> t_ns, std::size_t min_samples) {
  TB_THROW_UNLESS(t_ns.size() >= min_samples, caller, "(): expected at least ", min_samples, " timestamps, got ",
                  t_ns.size());
  for (std::size_t i = 1; i < t_ns.size(); ++i) {
    TB_THROW_UNLESS(t_ns[i] > t_ns[i - 1], caller, "(): t_ns[", i, "] = ", t_ns[i], " is not after t_ns[", i - 1,
                    "] = ", t_ns[i - 1], "; timestamps must increase strictly");
  }
}

double InterpolateAt(std::span<const std::int64_t> t_ns, std::span<const double> values, double t,
                     std::size_t& cursor) {
  const std::size_t last = t_ns.size() - 1;
  if (cursor >= last) cursor = 0;
  // Walk forward (the common case) or restart from the beginning if the caller went back in time.
  if (static_cast<double>(t_ns[cursor]) > t) cursor = 0;
  while (cursor + 1 < last && static_cast<double>(t_ns[cursor + 1]) <= t) ++cursor;
  if (last == 0) return values[0];
  const double t0 = static_cast<double>(t_ns[cursor]);
  const double t1 = static_cast<double>(t_ns[cursor + 1]);
  const double alpha = std::clamp((t - t0) / (t1 - t0), 0.0, 1.0);
  return values[cursor] + alpha * (values[cursor + 1] - values[cursor]);
}

double Quantile(std::span<double> values, double fraction) {
  TB_DEMAND(!values.empty());
  const double rank = fraction * static_cast<double>(values.size() - 1);
  const auto lower = static_cast<std::size_t>(std::floor(rank));
  const std::size_t upper = std::min(lower + 1, values.size() - 1);
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(lower), values.end());
  const double low_value = values[lower];
  // After nth_element every element past `lower` is >= it, so the next order statistic is their minimum.
  const double high_value =
      upper == lower ? low_value
                     : *std::min_element(values.begin() + static_cast<std::ptrdiff_t>(upper), values.end());
  return low_value + (rank - static_cast<double>(lower)) * (high_value - low_value);
}

}  // namespace internal

std::int64_t MedianInterval(std::span<const std::int64_t> t_ns) {
  internal::CheckTimestamps("MedianInterval", t_ns, 2);
  std::vector<double> intervals(t_ns.size() - 1);
  for (std::size_t i = 1; i < t_ns.size(); ++i) intervals[i - 1] = static_cast<double>(t_ns[i] - t_ns[i - 1]);
  return std::llround(internal::Quantile(intervals, 0.5));
}

UniformSeries ResampleUniform(std::span<const std::int64_t> t_ns, std::span<const double> values,
                              std::int64_t step_ns) {
  internal::CheckSameLength("ResampleUniform", "t_ns", t_ns.size(), "values", values.size());
  internal::CheckTimestamps("ResampleUniform", t_ns, 2);
  internal::CheckFinite("ResampleUniform", "values", values);
  TB_THROW_UNLESS(step_ns > 0, "ResampleUniform(): step_ns is ", step_ns, "; expected > 0");
  UniformSeries out;
  out.t0_ns = t_ns.front();
  out.step_ns = step_ns;
  const std::int64_t count = (t_ns.back() - t_ns.front()) / step_ns + 1;
  out.values.resize(static_cast<std::size_t>(count));
  std::size_t cursor = 0;
  for (std::int64_t i = 0; i < count; ++i) {
    const double t = static_cast<double>(out.t0_ns + i * step_ns);
    out.values[static_cast<std::size_t>(i)] = internal::InterpolateAt(t_ns, values, t, cursor);
  }
  return out;
}

}  // namespace tb::scoring
