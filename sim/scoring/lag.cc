#include "sim/scoring/lag.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "retarget/core/error.h"
#include "sim/scoring/error_stats.h"
#include "sim/scoring/time_series.h"

namespace tb::scoring {
namespace {

constexpr double kNsPerS = 1e9;

double StandardDeviation(const std::vector<double>& values) {
  double mean = 0.0;
  for (double v : values) mean += v;
  mean /= static_cast<double>(values.size());
  double sum_sq = 0.0;
  for (double v : values) sum_sq += (v - mean) * (v - mean);
  return std::sqrt(sum_sq / static_cast<double>(values.size()));
}

// Pearson correlation of x[k] and y[k + lag] over their overlap (lag may be negative). Means and norms are taken
// over the overlap only, so the value is a true correlation in [-1, 1] for every lag.
double OverlapCorrelation(const std::vector<double>& x, const std::vector<double>& y, std::ptrdiff_t lag) {
  const std::size_t shift = static_cast<std::size_t>(lag < 0 ? -lag : lag);
  const std::size_t n = x.size() - shift;
  // x_at(k) and y_at(k) are the k-th pair of the overlap.
  const std::size_t x_start = lag < 0 ? shift : 0;
  const std::size_t y_start = lag < 0 ? 0 : shift;
  double mean_x = 0.0;
  double mean_y = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    mean_x += x[x_start + k];
    mean_y += y[y_start + k];
  }
  mean_x /= static_cast<double>(n);
  mean_y /= static_cast<double>(n);
  double sxy = 0.0;
  double sxx = 0.0;
  double syy = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double dx = x[x_start + k] - mean_x;
    const double dy = y[y_start + k] - mean_y;
    sxy += dx * dy;
    sxx += dx * dx;
    syy += dy * dy;
  }
  const double denominator = std::sqrt(sxx * syy);
  return denominator > 0.0 ? sxy / denominator : 0.0;
}

std::span<const double> Column(const Eigen::Ref<const Eigen::MatrixXd>& m, Eigen::Index j) {
  return {m.col(j).data(), static_cast<std::size_t>(m.rows())};
}

}  // namespace

std::string_view LagStatusName(LagStatus status) {
  switch (status) {
    case LagStatus::kOk: return "ok";
    case LagStatus::kTooShort: return "too_short";
    case LagStatus::kStillSignal: return "still_signal";
    case LagStatus::kLowCorrelation: return "low_correlation";
    case LagStatus::kPeakAtWindowEdge: return "peak_at_window_edge";
  }
  return "unknown";
}

LagEstimate EstimateLag(std::span<const std::int64_t> t_ns, const Eigen::Ref<const Eigen::MatrixXd>& reference,
                        const Eigen::Ref<const Eigen::MatrixXd>& response, const LagConfig& config) {
  constexpr std::string_view kCaller = "EstimateLag";
  internal::CheckSameLength(kCaller, "t_ns", t_ns.size(), "reference", static_cast<std::size_t>(reference.rows()));
  internal::CheckSameLength(kCaller, "reference", static_cast<std::size_t>(reference.rows()), "response",
                            static_cast<std::size_t>(response.rows()));
  TB_THROW_UNLESS(reference.cols() == response.cols() && reference.cols() > 0, kCaller, "(): reference has ",
                  reference.cols(), " columns and response ", response.cols(), "; expected the same number, >= 1");
  internal::CheckTimestamps(kCaller, t_ns, 2);
  for (Eigen::Index j = 0; j < reference.cols(); ++j) {
    internal::CheckFinite(kCaller, "reference", Column(reference, j));
    internal::CheckFinite(kCaller, "response", Column(response, j));
  }
  TB_THROW_UNLESS(std::isfinite(config.max_lag_s) && config.max_lag_s >= 0.0, kCaller, "(): max_lag_s is ",
                  config.max_lag_s, "; expected a finite value >= 0");
  TB_THROW_UNLESS(std::isfinite(config.min_lag_s) && config.min_lag_s <= 0.0, kCaller, "(): min_lag_s is ",
                  config.min_lag_s, "; expected a finite value <= 0");
  TB_THROW_UNLESS(std::isfinite(config.resample_step_s) && config.resample_step_s >= 0.0, kCaller,
                  "(): resample_step_s is ", config.resample_step_s, "; expected >= 0 (0: the median interval)");

  const std::int64_t step_ns = config.resample_step_s > 0.0 ? std::llround(config.resample_step_s * kNsPerS)
                                                            : MedianInterval(t_ns);
  LagEstimate estimate;
  estimate.step_s = static_cast<double>(step_ns) / kNsPerS;
  // The small epsilon keeps a window that is an exact multiple of the step (500 ms at 100 Hz) from losing its end.
  const auto max_lag = static_cast<std::ptrdiff_t>(std::floor(config.max_lag_s / estimate.step_s + 1e-9));
  const auto min_lag = -static_cast<std::ptrdiff_t>(std::floor(-config.min_lag_s / estimate.step_s + 1e-9));
  const auto widest = static_cast<std::size_t>(std::max(max_lag, -min_lag));

  // mean_curve[i] is r(min_lag + i).
  std::vector<double> mean_curve(static_cast<std::size_t>(max_lag - min_lag + 1), 0.0);
  int moving_columns = 0;
  for (Eigen::Index j = 0; j < reference.cols(); ++j) {
    const UniformSeries x = ResampleUniform(t_ns, Column(reference, j), step_ns);
    const UniformSeries y = ResampleUniform(t_ns, Column(response, j), step_ns);
    const std::size_t size = x.values.size();
    // Under half the series in the overlap, the correlation at long lags rests on too few samples to trust.
    if (size < 4 || size - std::min(size, widest) < size / 2) return estimate;
    if (StandardDeviation(x.values) < config.min_signal_std || StandardDeviation(y.values) < config.min_signal_std) {
      continue;
    }
    ++moving_columns;
    for (std::ptrdiff_t lag = min_lag; lag <= max_lag; ++lag) {
      mean_curve[static_cast<std::size_t>(lag - min_lag)] += OverlapCorrelation(x.values, y.values, lag);
    }
  }
  if (moving_columns == 0) {
    estimate.status = LagStatus::kStillSignal;
    return estimate;
  }
  for (double& r : mean_curve) r /= moving_columns;

  const auto best = static_cast<std::size_t>(std::max_element(mean_curve.begin(), mean_curve.end()) -
                                             mean_curve.begin());
  estimate.peak_correlation = mean_curve[best];
  if (estimate.peak_correlation < config.min_peak_correlation) {
    estimate.status = LagStatus::kLowCorrelation;
    return estimate;
  }
  const std::size_t last = mean_curve.size() - 1;
  if (last > 0 && (best == 0 || best == last)) {
    estimate.status = LagStatus::kPeakAtWindowEdge;
    return estimate;
  }
  // Sub-step refinement: the vertex of the parabola through the peak and its neighbours. A pure delay of 120 ms
  // is 10.8 steps at 90 Hz; without this the estimate could only be 10 or 11 steps.
  double offset = 0.0;
  if (best > 0 && best < last) {
    const double left = mean_curve[best - 1];
    const double right = mean_curve[best + 1];
    const double curvature = left - 2.0 * mean_curve[best] + right;
    if (curvature < 0.0) offset = std::clamp(0.5 * (left - right) / curvature, -0.5, 0.5);
  }
  estimate.status = LagStatus::kOk;
  estimate.lag_s = (static_cast<double>(static_cast<std::ptrdiff_t>(best) + min_lag) + offset) * estimate.step_s;
  return estimate;
}

LagEstimate EstimateLag(std::span<const std::int64_t> t_ns, std::span<const double> reference,
                        std::span<const double> response, const LagConfig& config) {
  const Eigen::Map<const Eigen::MatrixXd> x(reference.data(), static_cast<Eigen::Index>(reference.size()), 1);
  const Eigen::Map<const Eigen::MatrixXd> y(response.data(), static_cast<Eigen::Index>(response.size()), 1);
  return EstimateLag(t_ns, x, y, config);
}

double LagCompensatedRmse(std::span<const std::int64_t> t_ns, std::span<const double> reference,
                          std::span<const double> response, double lag_s, bool is_angle) {
  constexpr std::string_view kCaller = "LagCompensatedRmse";
  internal::CheckSameLength(kCaller, "t_ns", t_ns.size(), "reference", reference.size());
  internal::CheckSameLength(kCaller, "reference", reference.size(), "response", response.size());
  internal::CheckTimestamps(kCaller, t_ns, 2);
  internal::CheckFinite(kCaller, "reference", reference);
  internal::CheckFinite(kCaller, "response", response);
  TB_THROW_UNLESS(std::isfinite(lag_s), kCaller, "(): lag_s is ", lag_s, "; expected a finite value");
  const double shift_ns = lag_s * kNsPerS;
  const auto first = static_cast<double>(t_ns.front());
  const auto last = static_cast<double>(t_ns.back());
  double sum_sq = 0.0;
  std::size_t count = 0;
  std::size_t cursor = 0;
  for (std::size_t k = 0; k < t_ns.size(); ++k) {
    const double t = static_cast<double>(t_ns[k]) + shift_ns;
    if (t < first) continue;  // a leading response (negative lag) has no sample before the series
    if (t > last) break;
    const double raw = reference[k] - internal::InterpolateAt(t_ns, response, t, cursor);
    const double e = is_angle ? WrapAngle(raw) : raw;
    sum_sq += e * e;
    ++count;
  }
  TB_THROW_UNLESS(count > 0, kCaller, "(): lag_s = ", lag_s, " s is not shorter than the series (",
                  (last - static_cast<double>(t_ns.front())) / kNsPerS, " s); no samples overlap");
  return std::sqrt(sum_sq / static_cast<double>(count));
}

}  // namespace tb::scoring
