#include "retarget/graph/node.h"

#include "retarget/graph/parameter_state.h"

#include <utility>

#include "retarget/core/error.h"

namespace tb::retarget {
namespace {

std::optional<std::size_t> FindPort(const std::vector<PortSpec>& ports, std::string_view name) {
  for (std::size_t i = 0; i < ports.size(); ++i) {
    if (ports[i].name == name) return i;
  }
  return std::nullopt;
}

std::vector<std::string> PortNames(const std::vector<PortSpec>& ports) {
  std::vector<std::string> names;
  names.reserve(ports.size());
  for (const PortSpec& port : ports) names.push_back(port.name);
  return names;
}

}  // namespace

Node::Node(std::string name) : name_(std::move(name)) {}

std::optional<std::size_t> Node::FindInput(std::string_view name) const { return FindPort(inputs_, name); }
std::optional<std::size_t> Node::FindOutput(std::string_view name) const { return FindPort(outputs_, name); }

std::size_t Node::OutputIndex(std::string_view name) const {
  std::optional<std::size_t> index = FindOutput(name);
  TB_THROW_UNLESS(index.has_value(), "node '", name_, "' (", kind(), ") has no output '", name, "'; its outputs are ",
                  FormatNameList(OutputNames()));
  return *index;
}

std::vector<std::string> Node::InputNames() const { return PortNames(inputs_); }
std::vector<std::string> Node::OutputNames() const { return PortNames(outputs_); }

std::size_t Node::AddInput(std::string name, GroupType type, bool optional) {
  TB_THROW_UNLESS(!FindInput(name), "node '", name_, "' declares input '", name, "' twice");
  inputs_.push_back(PortSpec{std::move(name), std::move(type), optional});
  return inputs_.size() - 1;
}

std::size_t Node::AddOutput(std::string name, GroupType type, bool optional) {
  TB_THROW_UNLESS(!FindOutput(name), "node '", name_, "' declares output '", name, "' twice");
  outputs_.push_back(PortSpec{std::move(name), std::move(type), optional});
  return outputs_.size() - 1;
}

Node::~Node() = default;

ParameterState& Node::parameters() {
  if (!parameters_) parameters_ = std::make_unique<ParameterState>(name_);
  return *parameters_;
}

}  // namespace tb::retarget
