#include "sim/scoring/error_stats.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "sim/scoring/time_series.h"

namespace tb::scoring {

double WrapAngle(double angle_rad) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  // remainder() maps to [-pi, pi]; only the -pi end needs moving to make the interval half-open.
  const double wrapped = std::remainder(angle_rad, kTwoPi);
  return wrapped <= -std::numbers::pi ? wrapped + kTwoPi : wrapped;
}

ErrorStats ComputeErrorStats(std::span<const double> errors) {
  internal::CheckNotEmpty("ComputeErrorStats", "errors", errors.size());
  internal::CheckFinite("ComputeErrorStats", "errors", errors);
  ErrorStats stats;
  stats.num_samples = errors.size();
  std::vector<double> magnitudes(errors.size());
  double sum_sq = 0.0;
  double sum_abs = 0.0;
  for (std::size_t k = 0; k < errors.size(); ++k) {
    magnitudes[k] = std::abs(errors[k]);
    sum_sq += errors[k] * errors[k];
    sum_abs += magnitudes[k];
    stats.max_abs = std::max(stats.max_abs, magnitudes[k]);
  }
  const auto n = static_cast<double>(errors.size());
  stats.rmse = std::sqrt(sum_sq / n);
  stats.mae = sum_abs / n;
  stats.p95_abs = internal::Quantile(magnitudes, 0.95);
  return stats;
}

std::vector<double> TrackingErrors(std::span<const double> reference, std::span<const double> response,
                                   bool is_angle) {
  internal::CheckSameLength("TrackingErrors", "reference", reference.size(), "response", response.size());
  internal::CheckNotEmpty("TrackingErrors", "reference", reference.size());
  internal::CheckFinite("TrackingErrors", "reference", reference);
  internal::CheckFinite("TrackingErrors", "response", response);
  std::vector<double> errors(reference.size());
  for (std::size_t k = 0; k < reference.size(); ++k) {
    const double e = reference[k] - response[k];
    errors[k] = is_angle ? WrapAngle(e) : e;
  }
  return errors;
}

ErrorStats TrackingErrorStats(std::span<const double> reference, std::span<const double> response, bool is_angle) {
  return ComputeErrorStats(TrackingErrors(reference, response, is_angle));
}

}  // namespace tb::scoring
