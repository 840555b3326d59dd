#pragma once

// Hand scores (issue 16): how a robot hand's fingertips follow their retargeting targets, and whether the hand
// pinches when the human does.
//
// The targets are what dex-retargeting's optimisers aim at: the human's wrist -> fingertip vectors, scaled by the
// config's scaling_factor, in the robot hand's base frame (DexHandRetargeter's keypoints). The fingertips are the
// robot's fingertip links in that frame, at the commanded joints and at the follower's. So a fingertip error splits
// into what the optimiser could not reach (command vs target: joint limits, a robot hand shaped unlike a human one)
// and what the follower did not track (follower vs command); follower vs target is both.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sim/scoring/error_stats.h"

namespace tb::scoring {

/// When a pinch counts: the human's thumb and finger tips closer than `human_m`, the follower's closer than
/// `follower_m`. The follower's threshold is the larger: its tip frames sit at the ends of fingertip pads that are
/// wider than a human's, so tips whose pads touch are still about two pad thicknesses apart.
struct PinchThresholds {
  double human_m = 0.02;
  double follower_m = 0.03;
};

/// One hand's run, tick by tick, for fingers f = 0 .. F-1. Pinches are scored against finger 0 when it is the thumb.
/// The series hold at least num_ticks ticks: the closed loop sizes them for its whole capacity once, and only the
/// first num_ticks (those recorded) are read.
struct HandSeries {
  std::string hand;                  ///< the report's key: "left", "right", or the node's name
  std::string node;                  ///< the retargeter node
  std::vector<std::string> fingers;  ///< "thumb", "index", "middle", "ring", "little"
  std::vector<std::string> links;    ///< each finger's robot fingertip link
  std::size_t num_ticks = 0;        ///< the ticks recorded: the series' first num_ticks are the run
  std::vector<std::uint8_t> solved;  ///< per tick: the retargeter solved a frame (else it output zeros: no target)
  std::vector<double> target;        ///< ticks x F x 3 (m): the retargeting targets
  std::vector<double> command_tips;  ///< ticks x F x 3: the fingertips at the commanded joints
  std::vector<double> follower_tips; ///< ticks x F x 3: the follower's fingertips
  std::vector<double> human_pinch_m; ///< ticks x F: the human's thumb-to-finger-f tip distance (f = 0: 0)
};

/// Fingertip distances in mm, over the scored ticks on which the hand was solved.
struct FingertipScores {
  std::string finger;
  std::string link;
  ErrorStats follower_vs_target_mm;   ///< both effects together
  ErrorStats command_vs_target_mm;    ///< the retargeting residual
  ErrorStats follower_vs_command_mm;  ///< the follower's tracking
};

/// One finger pinched against the thumb.
struct PinchScores {
  std::string finger;
  std::size_t human_ticks = 0;     ///< scored, solved ticks on which the human pinched
  std::size_t follower_ticks = 0;  ///< of those, the ticks on which the follower pinched too
  /// follower_ticks / human_ticks; nullopt when the human never pinched (nothing to succeed at).
  std::optional<double> success_rate;
  /// The follower's thumb-finger tip distance over the human's pinch ticks (mm): median and largest.
  std::optional<double> follower_median_mm;
  std::optional<double> follower_max_mm;
};

struct HandScores {
  std::string hand;
  std::string node;
  std::size_t scored_ticks = 0;    ///< ticks from the settle window on with a solved frame
  std::size_t unsolved_ticks = 0;  ///< ticks from the settle window on without one (hand absent or unusable)
  /// Per finger; empty when no tick was solved (a criterion on it then fails to find it, as it should).
  std::vector<FingertipScores> fingertips;
  std::optional<ErrorStats> all_fingertips_mm;  ///< follower vs target, every finger's samples pooled
  PinchThresholds pinch_thresholds;
  std::vector<PinchScores> pinches;  ///< per non-thumb finger, when finger 0 is the thumb
};

/// Scores `series` from tick `first_tick` to num_ticks; values after num_ticks ticks are not read.
/// @throws std::exception if a series is shorter than num_ticks ticks of the fingers, or a value is not finite.
HandScores ScoreHand(const HandSeries& series, std::size_t first_tick, const PinchThresholds& thresholds = {});

}  // namespace tb::scoring
