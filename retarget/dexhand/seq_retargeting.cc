#include "retarget/dexhand/seq_retargeting.h"

#include <nlopt.h>

#include <filesystem>
#include <utility>

#include "retarget/core/error.h"

namespace tb::dex {

LowPassFilter::LowPassFilter(std::size_t size, double alpha)
    : alpha_(alpha), y_(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(size))) {
  set_alpha(alpha);
}

void LowPassFilter::set_alpha(double alpha) {
  TB_THROW_UNLESS(alpha >= 0.0 && alpha <= 1.0, "dex::LowPassFilter: alpha must be in [0, 1], got ", alpha);
  alpha_ = alpha;
}

const Eigen::VectorXd& LowPassFilter::Next(const Eigen::Ref<const Eigen::VectorXd>& x) {
  TB_DEMAND(x.size() == y_.size());
  if (!initialised_ || alpha_ == 1.0) {  // alpha 1 passes the sample through exactly (upstream: no filter)
    y_ = x;
    initialised_ = true;
  } else {
    y_ += alpha_ * (x - y_);
  }
  return y_;
}

double EffectiveLowPassAlpha(double low_pass_alpha) {
  return low_pass_alpha >= 0.0 && low_pass_alpha <= 1.0 ? low_pass_alpha : 1.0;
}

SeqRetargeting::SeqRetargeting(std::unique_ptr<Optimizer> optimizer, const RetargetingConfig& config)
    : optimizer_(std::move(optimizer)),
      filter_(optimizer_->kinematics().num_dofs(), EffectiveLowPassAlpha(config.low_pass_alpha)) {
  const Optimizer& opt = *optimizer_;
  const auto n = static_cast<Eigen::Index>(opt.num_targets());
  lower_.resize(n);
  upper_.resize(n);
  for (Eigen::Index t = 0; t < n; ++t) {
    const auto dof = static_cast<Eigen::Index>(opt.target_dofs()[static_cast<std::size_t>(t)]);
    lower_[t] = config.has_joint_limits ? opt.kinematics().lower_limits()[dof] : -kNoJointLimit;
    upper_[t] = config.has_joint_limits ? opt.kinematics().upper_limits()[dof] : kNoJointLimit;
  }
  if (config.has_joint_limits) {
    optimizer_->SetBounds(lower_.array() - kJointLimitMargin, upper_.array() + kJointLimitMargin);
  }
  last_qpos_ = 0.5 * (lower_ + upper_);
  warm_start_ = last_qpos_;
  x_ = last_qpos_;
  full_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(num_dofs()));
  output_ = full_;
}

SeqRetargeting SeqRetargeting::Build(const RetargetingConfig& config, const std::string& urdf_override) {
  const std::string& urdf = urdf_override.empty() ? config.urdf_path : urdf_override;
  TB_THROW_UNLESS(std::filesystem::is_regular_file(urdf), config.source, ": retargeting: urdf_path: the URDF '", urdf,
                  "' does not exist or is not a file");
  HandKinematics kinematics = HandKinematics::FromUrdfFile(urdf, config.add_dummy_free_joint);
  return SeqRetargeting(MakeOptimizer(config, std::move(kinematics)), config);
}

bool SeqRetargeting::Retarget(const Eigen::Ref<const ReferenceRows>& reference,
                              const Eigen::Ref<const Eigen::VectorXd>& fixed) {
  warm_start_ = last_qpos_.cwiseMax(lower_).cwiseMin(upper_);
  x_ = warm_start_;
  report_ = optimizer_->Solve(reference, fixed, x_);
  if (report_.nlopt_result == NLOPT_FAILURE) {
    x_ = warm_start_;  // upstream catches the RuntimeError and returns the warm start
  } else if (!report_.succeeded()) {
    return false;  // upstream's exception escapes SeqRetargeting: no state changes
  }
  for (Eigen::Index t = 0; t < x_.size(); ++t) x_[t] = static_cast<double>(static_cast<float>(x_[t]));
  last_qpos_ = x_;
  ++num_retargeting_;
  optimizer_->FullConfiguration(x_, fixed, full_);
  output_ = filter_.Next(full_);
  return true;
}

void SeqRetargeting::SetQpos(const Eigen::Ref<const Eigen::VectorXd>& full) {
  TB_THROW_UNLESS(static_cast<std::size_t>(full.size()) == num_dofs(), "dex::SeqRetargeting::SetQpos(): expected ",
                  num_dofs(), " values (one per dof), got ", full.size());
  for (std::size_t t = 0; t < optimizer_->num_targets(); ++t) {
    last_qpos_[static_cast<Eigen::Index>(t)] = full[static_cast<Eigen::Index>(optimizer_->target_dofs()[t])];
  }
}

void SeqRetargeting::Reset() {
  last_qpos_ = 0.5 * (lower_ + upper_);
  num_retargeting_ = 0;
}

}  // namespace tb::dex
