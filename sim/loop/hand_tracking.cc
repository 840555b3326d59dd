#include "sim/loop/hand_tracking.h"

#include <algorithm>
#include <array>
#include <optional>
#include <utility>

#include "retarget/core/error.h"
#include "retarget/nodes/dex_hand_retargeter.h"

namespace tb::loop {
namespace {

// MediaPipe's wrist and fingertips (dex-retargeting's human keypoints).
constexpr int kWrist = 0;
constexpr int kThumbTip = 4;
constexpr std::array<std::pair<int, const char*>, 5> kFingertips = {
    {{4, "thumb"}, {8, "index"}, {12, "middle"}, {16, "ring"}, {20, "little"}}};

const char* FingerOf(int keypoint) {
  for (const auto& [index, name] : kFingertips) {
    if (index == keypoint) return name;
  }
  return nullptr;
}

// One wrist -> fingertip row of a hand's optimiser.
struct FingerRow {
  int human_tip = 0;
  std::string task_link;
  std::string origin_link;
};

// The rows of `node`'s optimiser from the human wrist to a fingertip, with their robot links; empty for a position
// hand (see the header).
std::vector<FingerRow> FingerRowsOf(const retarget::DexHandRetargeter& node) {
  const dex::Optimizer& optimizer = node.retargeting().optimizer();
  const dex::RetargetingConfig& config = node.retargeting_config();
  const std::vector<int>& origin = optimizer.human_origin_indices();
  const std::vector<int>& task = optimizer.human_task_indices();
  std::vector<FingerRow> rows;
  if (optimizer.type() == dex::RetargetingType::kVector) {
    for (std::size_t i = 0; i < task.size(); ++i) {
      if (origin[i] != kWrist || FingerOf(task[i]) == nullptr) continue;
      rows.push_back({task[i], (*config.target_task_link_names)[i], (*config.target_origin_link_names)[i]});
    }
  } else if (optimizer.type() == dex::RetargetingType::kDexPilot) {
    // DexPilot's rows: the fingertip pairs, then wrist -> fingertip i for each finger_tip_link_names[i], in order.
    std::size_t finger = 0;
    for (std::size_t i = 0; i < task.size(); ++i) {
      if (origin[i] != kWrist || FingerOf(task[i]) == nullptr) continue;
      rows.push_back({task[i], (*config.finger_tip_link_names)[finger++], *config.wrist_link_name});
    }
  }
  // The thumb first: pinches are scored against it.
  std::stable_sort(rows.begin(), rows.end(),
                   [](const FingerRow& a, const FingerRow& b) { return a.human_tip < b.human_tip; });
  return rows;
}

// The graph's hands: its DexHandRetargeter nodes and a DexBiManualRetargeter's two.
std::vector<const retarget::DexHandRetargeter*> HandsOf(const retarget::Graph& graph) {
  std::vector<const retarget::DexHandRetargeter*> hands;
  for (std::size_t n = 0; n < graph.num_nodes(); ++n) {
    const retarget::Node& node = graph.node(n);
    if (const auto* hand = dynamic_cast<const retarget::DexHandRetargeter*>(&node)) hands.push_back(hand);
    if (const auto* both = dynamic_cast<const retarget::DexBiManualRetargeter*>(&node)) {
      hands.push_back(&both->left());
      hands.push_back(&both->right());
    }
  }
  return hands;
}

}  // namespace

std::size_t HandTracking::MaxFingertips(const retarget::Graph& graph) {
  return HandsOf(graph).size() * kFingertips.size();
}

struct HandTracking::Hand {
  const retarget::DexHandRetargeter* node = nullptr;
  std::vector<int> human_tip;  // per finger
  scoring::HandSeries series;
  sim::SitePositions tips;
  std::vector<double> scratch;  // 3 x fingers
};

HandTracking::HandTracking(const retarget::Graph& graph, const sim::Model& model, std::size_t capacity_ticks,
                           scoring::PinchThresholds thresholds)
    : capacity_(capacity_ticks), thresholds_(thresholds) {
  for (const retarget::DexHandRetargeter* node : HandsOf(graph)) {
    const std::string side = node->is_left() ? "left" : "right";
    const std::vector<FingerRow> rows = FingerRowsOf(*node);
    if (rows.empty()) {
      unscored_.push_back("hand '" + node->name() + "': a " +
                          std::string(dex::ToString(node->retargeting().optimizer().type())) +
                          " retargeter has no wrist -> fingertip targets to score");
      continue;
    }
    // The two-hand scene's names first, then the one-hand scene's.
    auto has_all = [&](const std::string& prefix) {
      return std::all_of(rows.begin(), rows.end(), [&](const FingerRow& row) {
        return model.FindId("site", prefix + row.task_link) && model.FindId("body", prefix + row.origin_link);
      });
    };
    std::optional<std::string> prefix;
    if (has_all(side + "_")) {
      prefix = side + "_";
    } else if (has_all("")) {
      prefix = "";
    }
    if (!prefix) {
      unscored_.push_back("hand '" + node->name() + "': the follower has no site '" + rows.front().task_link +
                          "' in body '" + rows.front().origin_link + "' (nor '" + side + "_" +
                          rows.front().task_link + "' in '" + side + "_" + rows.front().origin_link +
                          "') for every fingertip");
      continue;
    }
    std::vector<sim::SiteInBody> sites;
    scoring::HandSeries series{.hand = side, .node = node->name()};
    std::vector<int> human_tip;
    for (const FingerRow& row : rows) {
      sites.push_back({*prefix + row.task_link, *prefix + row.origin_link});
      series.fingers.emplace_back(FingerOf(row.human_tip));
      series.links.push_back(row.task_link);
      human_tip.push_back(row.human_tip);
    }
    const std::size_t fingers = rows.size();
    series.solved.assign(capacity_ticks, 0);
    series.target.assign(capacity_ticks * fingers * 3, 0.0);
    series.human_pinch_m.assign(capacity_ticks * fingers, 0.0);
    hands_.push_back(std::make_unique<Hand>(Hand{.node = node,
                                                 .human_tip = std::move(human_tip),
                                                 .series = std::move(series),
                                                 .tips = sim::SitePositions(model, std::move(sites)),
                                                 .scratch = std::vector<double>(3 * fingers, 0.0)}));
  }
  // Two hands on one side (two right-hand retargeters) are told apart by their nodes' names.
  for (auto& hand : hands_) {
    const auto same_side = std::count_if(hands_.begin(), hands_.end(), [&](const std::unique_ptr<Hand>& other) {
      return other->series.hand == hand->series.hand;
    });
    if (same_side > 1) hand->series.hand = hand->series.node;
  }
}

HandTracking::HandTracking(HandTracking&&) noexcept = default;
HandTracking& HandTracking::operator=(HandTracking&&) noexcept = default;
HandTracking::~HandTracking() = default;

std::vector<std::string> HandTracking::hand_names() const {
  std::vector<std::string> names;
  for (const auto& hand : hands_) names.push_back(hand->series.hand);
  return names;
}

const scoring::HandSeries& HandTracking::series(std::size_t h) const { return hands_.at(h)->series; }

void HandTracking::Clear() {
  num_ticks_ = 0;
  for (auto& hand : hands_) hand->series.num_ticks = 0;
}

void HandTracking::Record() {
  TB_THROW_UNLESS(num_ticks_ < capacity_, "loop::HandTracking::Record(): the series are full (", capacity_,
                  " ticks)");
  const std::size_t k = num_ticks_++;
  for (auto& hand : hands_) {
    const retarget::DexHandRetargeter& node = *hand->node;
    scoring::HandSeries& series = hand->series;
    const std::size_t fingers = series.fingers.size();
    series.num_ticks = num_ticks_;  // the series stay sized for the capacity: ScoreHand reads the first num_ticks
    series.solved[k] = node.last_frame_solved() ? 1 : 0;
    const auto& keypoints = node.last_keypoints();  // wrist-relative, in the robot hand's base frame (m)
    const double scaling = node.retargeting().optimizer().scaling_factor();
    for (std::size_t f = 0; f < fingers; ++f) {
      const auto tip = keypoints.row(hand->human_tip[f]);
      const auto target = scaling * (tip - keypoints.row(kWrist));
      for (int c = 0; c < 3; ++c) series.target[(k * fingers + f) * 3 + static_cast<std::size_t>(c)] = target[c];
      series.human_pinch_m[k * fingers + f] = f == 0 ? 0.0 : (tip - keypoints.row(kThumbTip)).norm();
    }
  }
}

std::vector<scoring::HandScores> HandTracking::Compute(const sim::Data& background,
                                                       std::span<const sim::QposAddress> joints,
                                                       const Eigen::Ref<const Eigen::MatrixXd>& command,
                                                       const Eigen::Ref<const Eigen::MatrixXd>& follower,
                                                       std::size_t first_tick) {
  const auto ticks = static_cast<Eigen::Index>(num_ticks_);
  const auto columns = static_cast<Eigen::Index>(joints.size());
  TB_THROW_UNLESS(command.rows() == ticks && follower.rows() == ticks && command.cols() == columns &&
                      follower.cols() == columns,
                  "loop::HandTracking::Compute(): expected ", ticks, " x ", columns, " command and follower series");
  std::vector<scoring::HandScores> scores;
  std::vector<double> q(joints.size());
  for (auto& hand : hands_) {
    scoring::HandSeries& series = hand->series;
    const std::size_t values = 3 * series.fingers.size();
    series.command_tips.assign(num_ticks_ * values, 0.0);
    series.follower_tips.assign(num_ticks_ * values, 0.0);
    hand->tips.SetBackground(background);
    for (Eigen::Index k = 0; k < ticks; ++k) {
      const auto at = static_cast<std::ptrdiff_t>(static_cast<std::size_t>(k) * values);
      for (Eigen::Index j = 0; j < columns; ++j) q[static_cast<std::size_t>(j)] = command(k, j);
      hand->tips.Compute(joints, q, hand->scratch);
      std::copy(hand->scratch.begin(), hand->scratch.end(), series.command_tips.begin() + at);
      for (Eigen::Index j = 0; j < columns; ++j) q[static_cast<std::size_t>(j)] = follower(k, j);
      hand->tips.Compute(joints, q, hand->scratch);
      std::copy(hand->scratch.begin(), hand->scratch.end(), series.follower_tips.begin() + at);
    }
    scores.push_back(scoring::ScoreHand(series, first_tick, thresholds_));
  }
  return scores;
}

}  // namespace tb::loop
