// Model::FromUrdfFile / FromUrdfString: urdfdom parses, this file turns its link tree into a kin::Model.
//
// Two things urdfdom does not give us are recovered from the XML itself (with TinyXML, the parser urdfdom is built
// on and exports):
// - File order. urdfdom keeps joints and links in std::maps and fills each link's child_joints in that
//   (alphabetical) order, so a tree walk over child_joints would number joints by name. We read the <joint> order
//   from the document and visit children in it.
// - Clear messages for joint types URDF does not define (spherical, ball, ...): urdfdom only says it failed.
// urdfdom reports its own parse errors through console_bridge, by default on stdout, which would corrupt a
// command's JSON-lines output; we capture them for our exception message instead.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include "retarget/core/error.h"
#include "retarget/core/read_file.h"
#include "retarget/kinematics/model.h"

namespace tb::kin {
namespace {

// Below this norm a movable joint's axis is treated as missing rather than normalised.
constexpr double kMinAxisNorm = 1e-12;

// Collects urdfdom's error text while installed; passes warnings on to stderr.
class CapturingOutputHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char* /*filename*/, int /*line*/) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) {
      if (!errors_.empty()) errors_ += "; ";
      errors_ += text;
    } else if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      std::fprintf(stderr, "urdfdom warning: %s\n", text.c_str());
    }
  }
  const std::string& errors() const { return errors_; }

 private:
  std::string errors_;
};

// console_bridge's handler is process-global; the mutex keeps two of our loads from swapping it under each other.
std::mutex& UrdfdomMutex() {
  static std::mutex mutex;
  return mutex;
}

// Installs a console_bridge handler for one scope, so an exception from urdfdom cannot leave ours installed.
class OutputHandlerGuard {
 public:
  explicit OutputHandlerGuard(console_bridge::OutputHandler* handler) { console_bridge::useOutputHandler(handler); }
  ~OutputHandlerGuard() { console_bridge::restorePreviousOutputHandler(); }
  OutputHandlerGuard(const OutputHandlerGuard&) = delete;
  OutputHandlerGuard& operator=(const OutputHandlerGuard&) = delete;
};

// Where messages start: "kin::Model::FromUrdfFile(): URDF file 'x.urdf': ", and how the file is read.
struct Context {
  std::string prefix;
  UrdfOptions options;
};

// The <joint> elements directly under <robot>, in document order, and a check of their type attribute.
std::unordered_map<std::string, std::size_t> ScanJointOrder(const std::string& xml, const Context& context) {
  TiXmlDocument document;
  document.Parse(xml.c_str());
  TB_THROW_UNLESS(!document.Error(), context.prefix, "not well-formed XML (line ", document.ErrorRow(),
                  ", column ", document.ErrorCol(), "): ", document.ErrorDesc());
  const TiXmlElement* robot = document.FirstChildElement("robot");
  TB_THROW_UNLESS(robot != nullptr, context.prefix, "not a URDF: there is no <robot> element");

  static constexpr std::array<std::string_view, 6> kUrdfTypes = {"revolute", "continuous", "prismatic",
                                                                 "fixed",    "floating",   "planar"};
  std::unordered_map<std::string, std::size_t> order;
  for (const TiXmlElement* joint = robot->FirstChildElement("joint"); joint != nullptr;
       joint = joint->NextSiblingElement("joint")) {
    const char* name = joint->Attribute("name");
    const char* type = joint->Attribute("type");
    if (name == nullptr || type == nullptr) continue;  // urdfdom rejects these below, with its own message
    const bool known = std::find(kUrdfTypes.begin(), kUrdfTypes.end(), std::string_view(type)) != kUrdfTypes.end();
    TB_THROW_UNLESS(known, context.prefix, "joint '", name, "' (line ", joint->Row(), ") has type '", type,
                    "', which URDF does not define; multi-DOF joints are not supported. Supported types: ",
                    FormatNameList(std::array<std::string_view, 4>{"revolute", "continuous", "prismatic", "fixed"}));
    order.emplace(name, order.size());
  }
  return order;
}

urdf::ModelInterfaceSharedPtr ParseWithUrdfdom(const std::string& xml, const Context& context) {
  CapturingOutputHandler handler;
  urdf::ModelInterfaceSharedPtr model;
  {
    const std::lock_guard<std::mutex> lock(UrdfdomMutex());
    const OutputHandlerGuard guard(&handler);
    model = urdf::parseURDF(xml);
  }
  TB_THROW_UNLESS(model != nullptr, context.prefix, "not a valid URDF (urdfdom: ",
                  handler.errors().empty() ? std::string("no reason given") : handler.errors(), ")");
  return model;
}

Eigen::Isometry3d ToIsometry(const urdf::Pose& pose) {
  const Eigen::Quaterniond rotation(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = rotation.normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return X;
}

// Converts one urdfdom joint, checking what kin::Model does not support.
Joint ConvertJoint(const urdf::Joint& source, LinkIndex parent, LinkIndex child, const Context& context) {
  Joint joint;
  joint.name = source.name;
  joint.parent = parent;
  joint.child = child;
  const std::string what = "joint '" + source.name + "' (" + source.parent_link_name + " -> " +
                           source.child_link_name + ")";
  switch (source.type) {
    case urdf::Joint::REVOLUTE: joint.type = JointType::kRevolute; break;
    case urdf::Joint::CONTINUOUS: joint.type = JointType::kContinuous; break;
    case urdf::Joint::PRISMATIC: joint.type = JointType::kPrismatic; break;
    case urdf::Joint::FIXED: joint.type = JointType::kFixed; break;
    case urdf::Joint::FLOATING:
      TB_THROW(context.prefix, what, " is floating (6 DOF): only fixed-base models with single-DOF joints are "
               "supported (multi-DOF joints are not); fix the base by removing the joint or making it fixed");
    case urdf::Joint::PLANAR:
      TB_THROW(context.prefix, what, " is planar (3 DOF): multi-DOF joints are not supported; model it as two "
               "prismatic joints and a revolute one");
    default:
      TB_THROW(context.prefix, what, " has an unknown type");
  }
  TB_THROW_UNLESS(source.mimic == nullptr || context.options.allow_mimic_joints, context.prefix, what,
                  " mimics joint '", source.mimic ? source.mimic->joint_name : std::string(),
                  "': mimic joints are not supported; declare it as an independent joint");
  if (source.mimic) {
    joint.mimic = JointMimic{source.mimic->joint_name, source.mimic->multiplier, source.mimic->offset};
  }
  joint.X_PJ = ToIsometry(source.parent_to_joint_origin_transform);

  if (!joint.is_movable()) return joint;
  const Eigen::Vector3d axis(source.axis.x, source.axis.y, source.axis.z);
  TB_THROW_UNLESS(axis.norm() > kMinAxisNorm, context.prefix, what, " is ", ToString(joint.type),
                  " but its <axis> is zero");
  joint.axis_J = axis.normalized();
  if (source.limits) {
    joint.velocity_limit = source.limits->velocity;
    joint.effort_limit = source.limits->effort;
  }
  if (joint.type == JointType::kContinuous) {
    joint.lower = -std::numeric_limits<double>::infinity();
    joint.upper = std::numeric_limits<double>::infinity();
  } else {
    // urdfdom refuses a revolute or prismatic joint without <limit>, so limits are present here.
    TB_DEMAND(source.limits != nullptr);
    joint.lower = source.limits->lower;
    joint.upper = source.limits->upper;
    TB_THROW_UNLESS(joint.lower <= joint.upper, context.prefix, what, " has lower limit ", joint.lower,
                    " > upper limit ", joint.upper);
  }
  return joint;
}

Model BuildModel(const std::string& xml, std::string source, const Context& context) {
  const std::unordered_map<std::string, std::size_t> file_order = ScanJointOrder(xml, context);
  const urdf::ModelInterfaceSharedPtr urdf_model = ParseWithUrdfdom(xml, context);
  const urdf::LinkConstSharedPtr root = urdf_model->getRoot();
  TB_THROW_UNLESS(root != nullptr, context.prefix, "no root link");

  // Depth-first pre-order with an explicit stack; children pushed in reverse file order so they pop in file order.
  std::vector<std::string> link_names;
  std::vector<Joint> joints;
  struct Pending {
    urdf::LinkConstSharedPtr link;
    LinkIndex parent;
    urdf::JointConstSharedPtr joint;  // null for the root
  };
  std::vector<Pending> stack{{root, LinkIndex{0}, nullptr}};
  while (!stack.empty()) {
    const Pending pending = stack.back();
    stack.pop_back();
    const LinkIndex index{link_names.size()};
    link_names.push_back(pending.link->name);
    if (pending.joint) joints.push_back(ConvertJoint(*pending.joint, pending.parent, index, context));

    std::vector<urdf::JointSharedPtr> children = pending.link->child_joints;
    for (const urdf::JointSharedPtr& child : children) TB_DEMAND(file_order.count(child->name) == 1);
    std::sort(children.begin(), children.end(), [&](const urdf::JointSharedPtr& a, const urdf::JointSharedPtr& b) {
      return file_order.at(a->name) > file_order.at(b->name);
    });
    for (const urdf::JointSharedPtr& child : children) {
      const urdf::LinkConstSharedPtr child_link = urdf_model->getLink(child->child_link_name);
      TB_DEMAND(child_link != nullptr);
      stack.push_back({child_link, index, child});
    }
  }
  return Model(std::move(source), std::move(link_names), std::move(joints));
}

}  // namespace

Model Model::FromUrdfFile(const std::string& path, const UrdfOptions& options) {
  const Context context{"kin::Model::FromUrdfFile(): URDF file '" + path + "': ", options};
  const std::string text = ReadRegularFile(path, kMaxConfigFileBytes, "kin::Model::FromUrdfFile()", "URDF file");
  return BuildModel(text, path, context);
}

Model Model::FromUrdfString(const std::string& urdf_xml, const std::string& source_name, const UrdfOptions& options) {
  const Context context{"kin::Model::FromUrdfString(): URDF '" + source_name + "': ", options};
  return BuildModel(urdf_xml, source_name, context);
}

}  // namespace tb::kin
