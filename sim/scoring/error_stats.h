#pragma once

// Tracking-error statistics: RMSE, MAE, max abs and p95 of a reference-minus-response error, with angle errors
// wrapped to (-pi, pi].

#include <cstddef>
#include <span>
#include <vector>

namespace tb::scoring {

/// Wraps an angle (rad) to (-pi, pi]. An error of 2*pi - 0.1 is -0.1: the short way round, which is what a joint
/// that can turn through ±pi (the SO-101 wrist roll) actually has to travel.
double WrapAngle(double angle_rad);

/// Statistics of an error series, all in the error's unit (rad, m, mm or deg, as the caller's series).
struct ErrorStats {
  std::size_t num_samples = 0;
  double rmse = 0.0;     ///< sqrt(mean(e^2))
  double mae = 0.0;      ///< mean(|e|)
  double max_abs = 0.0;  ///< max(|e|)
  double p95_abs = 0.0;  ///< 95th percentile of |e|, linear interpolation between order statistics (NumPy default)
};

/// The statistics of `errors`.
/// @throws std::exception if `errors` is empty or holds a non-finite value.
ErrorStats ComputeErrorStats(std::span<const double> errors);

/// The per-sample error reference[k] - response[k], wrapped to (-pi, pi] when `is_angle`.
/// @param[in] reference the leader or command series.
/// @param[in] response the follower series, same length.
/// @throws std::exception if the lengths differ, the input is empty or holds a non-finite value.
std::vector<double> TrackingErrors(std::span<const double> reference, std::span<const double> response,
                                   bool is_angle);

/// ComputeErrorStats(TrackingErrors(reference, response, is_angle)).
/// @throws std::exception as TrackingErrors.
ErrorStats TrackingErrorStats(std::span<const double> reference, std::span<const double> response, bool is_angle);

}  // namespace tb::scoring
