#pragma once

// Achieved control cadence (LeRobot's CycleTimer idea, huggingface/lerobot@7427f318:docs/source/il_robots.mdx): the
// tick intervals a run actually had against the nominal control period.

#include <cstddef>
#include <cstdint>
#include <span>

namespace tb::scoring {

/// Tick-interval statistics. In a simulated closed loop sim time is the clock, so these are exact multiples of the
/// period unless ticks were skipped; on live hardware they show scheduling jitter.
struct CadenceStats {
  std::size_t num_intervals = 0;
  double nominal_period_s = 0.0;  ///< the configured control period, s
  double mean_s = 0.0;            ///< mean interval, s
  double p95_s = 0.0;             ///< 95th percentile interval, s (NumPy-default interpolation)
  double max_s = 0.0;             ///< longest interval, s
  double min_s = 0.0;             ///< shortest interval, s
  double achieved_hz = 0.0;       ///< 1 / mean_s
  std::size_t late_intervals = 0;  ///< intervals longer than late_factor * nominal_period_s
};

/// The cadence of the ticks at `t_ns`.
/// @param[in] t_ns tick times, ns, strictly increasing, at least 2.
/// @param[in] nominal_period_s the intended control period, s, > 0.
/// @param[in] late_factor an interval over late_factor * nominal_period_s counts as late; > 1.
/// @throws std::exception if fewer than 2 timestamps, they do not increase strictly, or a parameter is out of range.
CadenceStats ComputeCadence(std::span<const std::int64_t> t_ns, double nominal_period_s, double late_factor = 1.5);

}  // namespace tb::scoring
