#include "sim/scoring/smoothness.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/QR>

#include "retarget/core/error.h"
#include "sim/scoring/error_stats.h"
#include "sim/scoring/time_series.h"

namespace tb::scoring {
namespace {

constexpr double kNsPerS = 1e9;
// Below this peak speed (signal unit per second) a series is taken as not moving: the Savitzky-Golay derivative of
// a constant is zero only up to rounding, and dividing by that would turn noise into a score.
constexpr double kStillSpeed = 1e-9;

// Savitzky-Golay derivative weights for a window of 2m + 1 samples. Row m + s holds the weights that give the first
// (velocity) or third (jerk) derivative, per sample step, of the least-squares polynomial evaluated at offset s from
// the window centre, s in [-m, m]; the off-centre rows serve the first and last m samples of a series.
struct SavitzkyGolay {
  Eigen::MatrixXd velocity;  // (2m+1 x 2m+1)
  Eigen::MatrixXd jerk;      // (2m+1 x 2m+1)
};

SavitzkyGolay MakeSavitzkyGolay(int m, int order) {
  const int width = 2 * m + 1;
  // Abscissae scaled to [-1, 1] keep the Vandermonde matrix well conditioned for wide windows.
  const double scale = 1.0 / m;
  Eigen::MatrixXd vandermonde(width, order + 1);
  for (int i = 0; i < width; ++i) {
    for (int k = 0; k <= order; ++k) vandermonde(i, k) = std::pow((i - m) * scale, k);
  }
  // Coefficients c = fit * y of the polynomial sum_k c_k (u / m)^k over the window.
  const Eigen::MatrixXd fit = vandermonde.colPivHouseholderQr().solve(Eigen::MatrixXd::Identity(width, width));
  SavitzkyGolay sg{Eigen::MatrixXd::Zero(width, width), Eigen::MatrixXd::Zero(width, width)};
  for (int s = -m; s <= m; ++s) {
    const double u = s * scale;
    for (int k = 1; k <= order; ++k) {
      sg.velocity.row(s + m) += k * std::pow(u, k - 1) * scale * fit.row(k);
    }
    for (int k = 3; k <= order; ++k) {
      sg.jerk.row(s + m) += k * (k - 1) * (k - 2) * std::pow(u, k - 3) * scale * scale * scale * fit.row(k);
    }
  }
  return sg;
}

}  // namespace

std::optional<double> LogDimensionlessJerk(std::span<const std::int64_t> t_ns,
                                           const Eigen::Ref<const Eigen::MatrixXd>& positions,
                                           const SmoothnessConfig& config) {
  constexpr std::string_view kCaller = "LogDimensionlessJerk";
  internal::CheckSameLength(kCaller, "t_ns", t_ns.size(), "positions", static_cast<std::size_t>(positions.rows()));
  internal::CheckTimestamps(kCaller, t_ns, 2);
  TB_THROW_UNLESS(positions.cols() > 0, kCaller, "(): positions has no columns; expected one per dimension");
  TB_THROW_UNLESS(config.smoothing_order >= 3, kCaller, "(): smoothing_order is ", config.smoothing_order,
                  "; expected >= 3 (a lower-order polynomial has no third derivative)");
  TB_THROW_UNLESS(std::isfinite(config.smoothing_window_s) && config.smoothing_window_s >= 0.0, kCaller,
                  "(): smoothing_window_s is ", config.smoothing_window_s, "; expected >= 0");
  TB_THROW_UNLESS(std::isfinite(config.resample_step_s) && config.resample_step_s >= 0.0, kCaller,
                  "(): resample_step_s is ", config.resample_step_s, "; expected >= 0 (0: the median interval)");

  const std::int64_t step_ns = config.resample_step_s > 0.0 ? std::llround(config.resample_step_s * kNsPerS)
                                                            : MedianInterval(t_ns);
  const double dt = static_cast<double>(step_ns) / kNsPerS;
  std::vector<std::vector<double>> columns;
  for (Eigen::Index d = 0; d < positions.cols(); ++d) {
    const std::span<const double> column(positions.col(d).data(), static_cast<std::size_t>(positions.rows()));
    internal::CheckFinite(kCaller, "positions", column);
    columns.push_back(ResampleUniform(t_ns, column, step_ns).values);
  }
  const auto size = static_cast<int>(columns.front().size());
  const int m = std::max(static_cast<int>(std::lround(config.smoothing_window_s / (2.0 * dt))),
                         (config.smoothing_order + 2) / 2);
  const int width = 2 * m + 1;
  // Too short to fit a jerk: the metric is undefined, as for a still series (a run of a few ticks, or one scored
  // only from near its end), not an error that would cost the run its report.
  if (size < width) return std::nullopt;
  const SavitzkyGolay sg = MakeSavitzkyGolay(m, config.smoothing_order);

  double peak_speed_sq = 0.0;
  double integral = 0.0;
  for (int k = 0; k < size; ++k) {
    const int start = std::clamp(k - m, 0, size - width);
    const int row = k - start;  // = m + the offset from the window centre
    double speed_sq = 0.0;
    double jerk_sq = 0.0;
    for (const std::vector<double>& column : columns) {
      const Eigen::Map<const Eigen::VectorXd> window(column.data() + start, width);
      const double v = sg.velocity.row(row).dot(window) / dt;
      const double j = sg.jerk.row(row).dot(window) / (dt * dt * dt);
      speed_sq += v * v;
      jerk_sq += j * j;
    }
    peak_speed_sq = std::max(peak_speed_sq, speed_sq);
    // Trapezoid rule: the end samples carry half weight.
    integral += (k == 0 || k == size - 1 ? 0.5 : 1.0) * jerk_sq * dt;
  }
  if (std::sqrt(peak_speed_sq) < kStillSpeed) return std::nullopt;
  const double duration = (size - 1) * dt;
  return -std::log(duration * duration * duration / peak_speed_sq * integral);
}

std::optional<double> LogDimensionlessJerk(std::span<const std::int64_t> t_ns, std::span<const double> positions,
                                           const SmoothnessConfig& config) {
  const Eigen::Map<const Eigen::MatrixXd> x(positions.data(), static_cast<Eigen::Index>(positions.size()), 1);
  return LogDimensionlessJerk(t_ns, x, config);
}

int CountJumps(std::span<const double> samples, double threshold, bool is_angle) {
  internal::CheckFinite("CountJumps", "samples", samples);
  TB_THROW_UNLESS(std::isfinite(threshold) && threshold > 0.0, "CountJumps(): threshold is ", threshold,
                  "; expected a finite value > 0");
  int jumps = 0;
  for (std::size_t k = 1; k < samples.size(); ++k) {
    const double raw = samples[k] - samples[k - 1];
    if (std::abs(is_angle ? WrapAngle(raw) : raw) > threshold) ++jumps;
  }
  return jumps;
}

StallStats CountStalls(std::span<const std::int64_t> t_ns, std::span<const double> command,
                       std::span<const double> follower, const StallConfig& config, bool is_angle) {
  constexpr std::string_view kCaller = "CountStalls";
  internal::CheckSameLength(kCaller, "t_ns", t_ns.size(), "command", command.size());
  internal::CheckSameLength(kCaller, "command", command.size(), "follower", follower.size());
  internal::CheckTimestamps(kCaller, t_ns, 2);
  internal::CheckFinite(kCaller, "command", command);
  internal::CheckFinite(kCaller, "follower", follower);
  TB_THROW_UNLESS(config.command_speed_min >= 0.0 && config.follower_speed_max >= 0.0 && config.min_intervals >= 1,
                  kCaller, "(): command_speed_min = ", config.command_speed_min,
                  ", follower_speed_max = ", config.follower_speed_max, ", min_intervals = ", config.min_intervals,
                  "; expected speeds >= 0 and min_intervals >= 1");
  StallStats stats;
  int run = 0;
  std::int64_t run_ns = 0;
  // Closes the current run of stalled intervals, counting it if it is long enough.
  const auto close_run = [&] {
    if (run >= config.min_intervals) {
      ++stats.count;
      stats.stalled_intervals += run;
      stats.longest_s = std::max(stats.longest_s, static_cast<double>(run_ns) / kNsPerS);
    }
    run = 0;
    run_ns = 0;
  };
  for (std::size_t k = 1; k < t_ns.size(); ++k) {
    const std::int64_t interval_ns = t_ns[k] - t_ns[k - 1];
    const double dt = static_cast<double>(interval_ns) / kNsPerS;
    const double dc = command[k] - command[k - 1];
    const double df = follower[k] - follower[k - 1];
    const double command_speed = std::abs(is_angle ? WrapAngle(dc) : dc) / dt;
    const double follower_speed = std::abs(is_angle ? WrapAngle(df) : df) / dt;
    if (command_speed > config.command_speed_min && follower_speed <= config.follower_speed_max) {
      ++run;
      run_ns += interval_ns;
    } else {
      close_run();
    }
  }
  close_run();
  return stats;
}

}  // namespace tb::scoring
