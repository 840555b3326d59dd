#pragma once

// Timestamped series: the input checks every metric shares, and resampling onto a uniform clock.
//
// Timestamps are int64 nanoseconds on one monotonic clock. The closed loop samples uniformly at the control rate,
// but recorded traces do not, so the metrics that need a fixed step (cross-correlation, derivatives) resample first.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace tb::scoring {

/// A signal on a uniform clock: values[i] is the signal at t0_ns + i * step_ns.
struct UniformSeries {
  std::int64_t t0_ns = 0;
  std::int64_t step_ns = 0;
  std::vector<double> values;
};

/// The median of the intervals between consecutive timestamps, ns. The default resampling step: it is the control
/// period for a closed-loop run and robust to the odd late sample in a recorded trace.
/// @pre at least two strictly increasing timestamps.
/// @throws std::exception if fewer than two timestamps or they do not increase strictly.
std::int64_t MedianInterval(std::span<const std::int64_t> t_ns);

/// Resamples (t_ns, values) by linear interpolation onto t_ns[0] + i * step_ns for every i whose time is not after
/// the last timestamp. With step_ns equal to a uniform input's period this returns the input values exactly.
/// @param[in] step_ns the output step, ns, > 0.
/// @throws std::exception if the lengths differ, fewer than two samples, timestamps do not increase strictly, a
///         value is not finite or step_ns <= 0.
UniformSeries ResampleUniform(std::span<const std::int64_t> t_ns, std::span<const double> values,
                              std::int64_t step_ns);

namespace internal {

// Shared argument checks; each throws tb::Error whose message starts with `caller`.
void CheckNotEmpty(std::string_view caller, std::string_view what, std::size_t size);
void CheckSameLength(std::string_view caller, std::string_view what_a, std::size_t size_a, std::string_view what_b,
                     std::size_t size_b);
void CheckFinite(std::string_view caller, std::string_view what, std::span<const double> values);
// At least `min_samples` timestamps, strictly increasing.
void CheckTimestamps(std::string_view caller, std::span<const std::int64_t> t_ns, std::size_t min_samples);

// Linear interpolation of the series (t_ns, values) at time t (ns), which must lie in [t_ns.front(), t_ns.back()].
// `cursor` is the index of the interval searched from; callers that query increasing times pass the same cursor
// each call, which makes a sweep over the series O(N) instead of O(N log N).
double InterpolateAt(std::span<const std::int64_t> t_ns, std::span<const double> values, double t,
                     std::size_t& cursor);

// The `fraction` quantile (0..1) of `values` with linear interpolation between order statistics (NumPy's default,
// Hyndman & Fan type 7). Reorders `values`.
double Quantile(std::span<double> values, double fraction);

}  // namespace internal
}  // namespace tb::scoring
