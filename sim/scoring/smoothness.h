#pragma once

// Smoothness and glitch counts: log dimensionless jerk, jumps and stalls.

#include <cstdint>
#include <optional>
#include <span>

#include <Eigen/Core>

namespace tb::scoring {

/// How LogDimensionlessJerk differentiates.
struct SmoothnessConfig {
  double resample_step_s{0.0};     ///< uniform step the series is resampled to, s; 0: the median interval
  double smoothing_window_s{0.1};  ///< Savitzky-Golay window length, s (rounded to an odd number of samples,
                                   ///< at least smoothing_order + 2)
  int smoothing_order{3};          ///< Savitzky-Golay polynomial order, >= 3 (the third derivative must survive)
};

/// Log dimensionless jerk, speed form (Balasubramanian et al. 2015; Hogan & Sternad 2009):
///   LDJ = -ln( T^3 / v_peak^2 * integral over [0, T] of |d^3x/dt^3|^2 dt ),
/// with T the series duration, v_peak the peak speed |dx/dt| and x the position vector (one column per
/// dimension: one joint, or the 3 end-effector coordinates). Dimensionless, higher (closer to 0) is smoother; a
/// minimum-jerk point-to-point movement scores -ln(204.8) = -5.322 whatever its amplitude and duration.
/// The series is resampled to a uniform step, then velocity and jerk come from a Savitzky-Golay fit (a least-squares
/// polynomial over a sliding window; at the ends the window is clamped inside the series and the polynomial is
/// evaluated off-centre), because finite differences of a measured signal amplify its noise. The integral is a
/// trapezoid sum. Compare values only between series of similar duration: LDJ scores the whole series, so cut it
/// to the movement of interest.
/// @param[in] t_ns sample times, ns, strictly increasing.
/// @param[in] positions (N x D) one row per sample.
/// @return nullopt when the series never moves (peak speed 0) or, resampled, has fewer samples than the smoothing
///         window (no jerk can be fitted).
/// @throws std::exception if the lengths differ, timestamps do not increase strictly, a value is not finite or the
///         config is invalid.
std::optional<double> LogDimensionlessJerk(std::span<const std::int64_t> t_ns,
                                           const Eigen::Ref<const Eigen::MatrixXd>& positions,
                                           const SmoothnessConfig& config = {});

/// One-dimensional LogDimensionlessJerk.
std::optional<double> LogDimensionlessJerk(std::span<const std::int64_t> t_ns, std::span<const double> positions,
                                           const SmoothnessConfig& config = {});

/// The number of ticks k >= 1 with |x[k] - x[k-1]| > threshold (the difference wrapped to (-pi, pi] when
/// `is_angle`). A per-tick step, so the threshold depends on the control rate: a jump is a discontinuity (a
/// dropped or corrupted leader sample, a simulation blow-up), not fast motion.
/// @param[in] threshold per-tick step, in the signal's unit, > 0.
/// @throws std::exception if a value is not finite or threshold <= 0.
int CountJumps(std::span<const double> samples, double threshold, bool is_angle);

/// What counts as a stall.
struct StallConfig {
  double command_speed_min{0.05};   ///< the command moves when its speed exceeds this, unit/s (rad/s)
  double follower_speed_max{0.01};  ///< the follower is still when its speed is at most this, unit/s (rad/s)
  int min_intervals{10};            ///< a stall lasts at least this many consecutive tick intervals
};

/// Stalls of a follower against its command.
struct StallStats {
  int count = 0;             ///< number of stalls
  int stalled_intervals = 0;  ///< tick intervals inside stalls, over all stalls
  double longest_s = 0.0;    ///< duration of the longest stall, s
};

/// Counts stalls: maximal runs of at least StallConfig::min_intervals consecutive tick intervals in which the
/// command moves (|dc|/dt > command_speed_min) while the follower does not (|df|/dt <= follower_speed_max), with
/// d the per-interval difference (wrapped when `is_angle`) and dt the interval. Speeds rather than per-tick steps
/// keep the thresholds independent of the control rate. A follower pinned at a joint limit while its command goes
/// on is a stall, on purpose.
/// @throws std::exception if the lengths differ, fewer than 2 samples, timestamps do not increase strictly, a value
///         is not finite or the config is invalid.
StallStats CountStalls(std::span<const std::int64_t> t_ns, std::span<const double> command,
                       std::span<const double> follower, const StallConfig& config, bool is_angle);

}  // namespace tb::scoring
