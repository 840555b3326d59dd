#pragma once

// Latency between a reference (leader or command) and a response (follower) by cross-correlation, and the RMSE left
// once that latency is taken out (the correlation-peak delay estimate of García et al., "On-line estimation of
// communication time delay in a robotic teleoperation system", Lat. Am. Appl. Res. 33(4), 2003).
//
// Method: both signals are resampled by linear interpolation onto one uniform clock (step: LagConfig::resample_step_s,
// default the median tick interval). For every whole-step lag L in [min_lag, max_lag] the normalised correlation
// r(L) = Pearson correlation of reference[k] and response[k + L] over their overlap is computed; the estimate is the
// L with the highest r, refined to a fraction of a step by a parabola through r(L-1), r(L), r(L+1). The window
// reaches a little below zero so that a lag shorter than one step (a fast servo) is an interior peak that the
// parabola refines, not a peak on the window's edge; a peak on either edge gives no estimate.
// A signal that barely moves has no meaningful delay, so instead of a number the estimate then carries a status.
// A periodic signal whose period is shorter than the window has several equal peaks; score on chirps or on
// motions slower than the window.

#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include <Eigen/Core>

namespace tb::scoring {

/// Settings of the lag search.
struct LagConfig {
  double min_lag_s{-0.05};           ///< search window [min_lag_s, max_lag_s], s; min_lag_s <= 0: the response is
  double max_lag_s{0.5};             ///< assumed to lag, but a lead of a few ms must not sit on the window's edge
  double resample_step_s{0.0};       ///< resampling step, s; 0: the median interval of the timestamps
  double min_signal_std{1e-4};       ///< a reference or response whose standard deviation is below this (signal
                                     ///< unit, rad for joints) is "still": no lag estimate
  double min_peak_correlation{0.5};  ///< a peak normalised correlation below this gives no lag estimate
};

/// Why a lag estimate is, or is not, available.
enum class LagStatus {
  kOk,                ///< lag_s holds the estimate
  kTooShort,          ///< fewer than 4 resampled samples, or the overlap would be under half the series
  kStillSignal,       ///< the reference or the response hardly moves (std below LagConfig::min_signal_std)
  kLowCorrelation,    ///< the best correlation is below LagConfig::min_peak_correlation
  kPeakAtWindowEdge,  ///< the best lag is an end of the window: the true lag is probably outside it
};

/// "ok", "too_short", "still_signal", "low_correlation" or "peak_at_window_edge" (for report.json).
std::string_view LagStatusName(LagStatus status);

/// A lag estimate; plain data for report.json.
struct LagEstimate {
  LagStatus status = LagStatus::kTooShort;
  std::optional<double> lag_s;    ///< response delay, s; set only when status is kOk
  double peak_correlation = 0.0;  ///< highest normalised correlation in the window, in [-1, 1]; 0 if not computed
  double step_s = 0.0;            ///< resampling step the search used, s (the resolution before refinement)
};

/// Estimates how far `response` lags `reference`.
/// @param[in] t_ns sample times, ns, strictly increasing (uneven spacing is resampled).
/// @param[in] reference (N x J) one column per joint: leader or command. With J > 1 the columns share one lag: the
///            correlation curves of the columns that are not still are averaged before the peak search.
/// @param[in] response (N x J) the follower, same shape.
/// @throws std::exception if the shapes differ, fewer than 2 samples, timestamps do not increase strictly, a value
///         is not finite, or the config is invalid (max_lag_s < 0, min_lag_s > 0, resample_step_s < 0).
LagEstimate EstimateLag(std::span<const std::int64_t> t_ns, const Eigen::Ref<const Eigen::MatrixXd>& reference,
                        const Eigen::Ref<const Eigen::MatrixXd>& response, const LagConfig& config = {});

/// One-signal EstimateLag.
LagEstimate EstimateLag(std::span<const std::int64_t> t_ns, std::span<const double> reference,
                        std::span<const double> response, const LagConfig& config = {});

/// The RMSE of reference(t_k) - response(t_k + lag_s) over the samples with t_k + lag_s within the series; the
/// response is linearly interpolated between its samples, so no resampling is needed. Errors are wrapped to
/// (-pi, pi] when `is_angle`. lag_s = 0 gives the plain RMSE. For several joints shifted by one lag the pooled value
/// is sqrt(mean over joints of the squared per-joint values): every joint has the same overlap.
/// @param[in] lag_s the shift, s (negative: the response leads), shorter than the series.
/// @throws std::exception if the lengths differ, fewer than 2 samples, timestamps do not increase strictly, a value
///         is not finite, or lag_s is not finite or leaves no overlap.
double LagCompensatedRmse(std::span<const std::int64_t> t_ns, std::span<const double> reference,
                          std::span<const double> response, double lag_s, bool is_angle);

}  // namespace tb::scoring
