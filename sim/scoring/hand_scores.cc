#include "sim/scoring/hand_scores.h"

#include <algorithm>
#include <cmath>

#include "retarget/core/error.h"

namespace tb::scoring {
namespace {

constexpr double kMmPerM = 1000.0;

// The distance between the points at a[i..i+2] and b[j..j+2].
double Distance(const std::vector<double>& a, std::size_t i, const std::vector<double>& b, std::size_t j) {
  const double dx = a[i] - b[j];
  const double dy = a[i + 1] - b[j + 1];
  const double dz = a[i + 2] - b[j + 2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

// The median of `values` (reordered), which is not empty.
double Median(std::vector<double>& values) {
  const std::size_t middle = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(middle), values.end());
  const double upper = values[middle];
  if (values.size() % 2 == 1) return upper;
  const double lower = *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(middle));
  return 0.5 * (lower + upper);
}

}  // namespace

HandScores ScoreHand(const HandSeries& series, std::size_t first_tick, const PinchThresholds& thresholds) {
  const std::size_t fingers = series.fingers.size();
  const std::size_t ticks = series.num_ticks;
  TB_THROW_UNLESS(series.links.size() == fingers, "scoring::ScoreHand(): hand '", series.hand, "': ", fingers,
                  " fingers but ", series.links.size(), " links");
  // At least num_ticks ticks: the loop's series are sized for its capacity, and the ticks after the run are not read.
  const auto check_length = [&](std::size_t size, const char* name, std::size_t per_tick) {
    TB_THROW_UNLESS(size >= ticks * per_tick, "scoring::ScoreHand(): hand '", series.hand, "': series '", name,
                    "' holds ", size, " values; ", ticks, " ticks of ", fingers, " fingers need ",
                    ticks * per_tick);
  };
  check_length(series.solved.size(), "solved", 1);
  check_length(series.target.size(), "target", fingers * 3);
  check_length(series.command_tips.size(), "command_tips", fingers * 3);
  check_length(series.follower_tips.size(), "follower_tips", fingers * 3);
  check_length(series.human_pinch_m.size(), "human_pinch_m", fingers);
  HandScores scores{.hand = series.hand, .node = series.node, .pinch_thresholds = thresholds};
  std::vector<std::size_t> scored;
  for (std::size_t k = first_tick; k < ticks; ++k) {
    if (series.solved[k] != 0) {
      scored.push_back(k);
    } else {
      ++scores.unsolved_ticks;
    }
  }
  scores.scored_ticks = scored.size();
  if (scored.empty()) return scores;

  std::vector<double> all;
  std::vector<double> to_target, command_to_target, to_command;
  for (std::size_t f = 0; f < fingers; ++f) {
    to_target.clear();
    command_to_target.clear();
    to_command.clear();
    for (const std::size_t k : scored) {
      const std::size_t at = (k * fingers + f) * 3;
      to_target.push_back(kMmPerM * Distance(series.follower_tips, at, series.target, at));
      command_to_target.push_back(kMmPerM * Distance(series.command_tips, at, series.target, at));
      to_command.push_back(kMmPerM * Distance(series.follower_tips, at, series.command_tips, at));
    }
    all.insert(all.end(), to_target.begin(), to_target.end());
    scores.fingertips.push_back(FingertipScores{.finger = series.fingers[f],
                                                .link = series.links[f],
                                                .follower_vs_target_mm = ComputeErrorStats(to_target),
                                                .command_vs_target_mm = ComputeErrorStats(command_to_target),
                                                .follower_vs_command_mm = ComputeErrorStats(to_command)});
  }
  scores.all_fingertips_mm = ComputeErrorStats(all);

  if (fingers == 0 || series.fingers[0] != "thumb") return scores;
  std::vector<double> during_pinch;
  for (std::size_t f = 1; f < fingers; ++f) {
    PinchScores pinch{.finger = series.fingers[f]};
    during_pinch.clear();
    for (const std::size_t k : scored) {
      const double human = series.human_pinch_m[k * fingers + f];
      TB_THROW_UNLESS(std::isfinite(human), "scoring::ScoreHand(): hand '", series.hand, "': the human's pinch "
                      "distance of '", series.fingers[f], "' is not finite at tick ", k);
      if (human >= thresholds.human_m) continue;
      const double follower =
          Distance(series.follower_tips, k * fingers * 3, series.follower_tips, (k * fingers + f) * 3);
      ++pinch.human_ticks;
      if (follower < thresholds.follower_m) ++pinch.follower_ticks;
      during_pinch.push_back(kMmPerM * follower);
    }
    if (pinch.human_ticks > 0) {
      pinch.success_rate = static_cast<double>(pinch.follower_ticks) / static_cast<double>(pinch.human_ticks);
      pinch.follower_max_mm = *std::max_element(during_pinch.begin(), during_pinch.end());
      pinch.follower_median_mm = Median(during_pinch);
    }
    scores.pinches.push_back(std::move(pinch));
  }
  return scores;
}

}  // namespace tb::scoring
