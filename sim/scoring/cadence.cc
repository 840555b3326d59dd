#include "sim/scoring/cadence.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "retarget/core/error.h"
#include "sim/scoring/time_series.h"

namespace tb::scoring {

CadenceStats ComputeCadence(std::span<const std::int64_t> t_ns, double nominal_period_s, double late_factor) {
  constexpr std::string_view kCaller = "ComputeCadence";
  internal::CheckTimestamps(kCaller, t_ns, 2);
  TB_THROW_UNLESS(std::isfinite(nominal_period_s) && nominal_period_s > 0.0, kCaller, "(): nominal_period_s is ",
                  nominal_period_s, "; expected > 0");
  TB_THROW_UNLESS(std::isfinite(late_factor) && late_factor > 1.0, kCaller, "(): late_factor is ", late_factor,
                  "; expected > 1");
  CadenceStats stats;
  stats.num_intervals = t_ns.size() - 1;
  stats.nominal_period_s = nominal_period_s;
  std::vector<double> intervals(stats.num_intervals);
  for (std::size_t k = 1; k < t_ns.size(); ++k) intervals[k - 1] = static_cast<double>(t_ns[k] - t_ns[k - 1]) * 1e-9;
  stats.min_s = *std::min_element(intervals.begin(), intervals.end());
  stats.max_s = *std::max_element(intervals.begin(), intervals.end());
  // The mean interval is the span over the count: no rounding sum.
  stats.mean_s = static_cast<double>(t_ns.back() - t_ns.front()) * 1e-9 / static_cast<double>(stats.num_intervals);
  stats.achieved_hz = 1.0 / stats.mean_s;
  stats.late_intervals = static_cast<std::size_t>(std::count_if(
      intervals.begin(), intervals.end(), [&](double interval) { return interval > late_factor * nominal_period_s; }));
  stats.p95_s = internal::Quantile(intervals, 0.95);
  return stats;
}

}  // namespace tb::scoring
