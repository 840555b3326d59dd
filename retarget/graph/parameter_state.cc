#include "retarget/graph/parameter_state.h"

#include <charconv>
#include <cmath>
#include <random>
#include <system_error>

#include "retarget/core/error.h"

namespace tb::retarget {
namespace {

constexpr std::string_view kSet = "ParameterState::Set()";
// 2^63: every double in [-2^63, 2^63) converts to an int64 without overflow.
constexpr double kTwoPow63 = 9223372036854775808.0;

// The shortest text that reads back as the same double, so a message never shows "0.1 is above the maximum 0.1".
std::string FormatNumber(double value) {
  char buffer[64];
  const std::to_chars_result result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

std::string Describe(const ParameterValue& value) {
  if (const bool* b = std::get_if<bool>(&value)) return *b ? "true" : "false";
  if (const std::int64_t* i = std::get_if<std::int64_t>(&value)) return std::to_string(*i);
  if (const double* d = std::get_if<double>(&value)) return FormatNumber(*d);
  std::string out = "[";
  for (const double element : std::get<std::vector<double>>(value)) {
    if (out.size() > 1) out += ", ";
    out += FormatNumber(element);
  }
  return out + "]";
}

}  // namespace

std::string ParameterSpec::Expectation() const {
  switch (kind) {
    case ParameterKind::kBool: return "a bool";
    case ParameterKind::kInt: return "an integer";
    case ParameterKind::kFloat: return "a number";
    case ParameterKind::kVector:
      return std::to_string(element_names.size()) + " numbers " + FormatNameList(element_names);
  }
  TB_DEMAND(false);
}

namespace {

bool IsIntegral(double value) {
  return std::isfinite(value) && value == std::trunc(value) && value >= -kTwoPow63 && value < kTwoPow63;
}

std::optional<std::string> CheckNumber(double value, double min_value, double max_value) {
  // JSON cannot hold NaN or infinity, and no tuning knob means either, so both are rejected even when unbounded.
  if (!std::isfinite(value)) return FormatNumber(value) + " is not a finite number";
  if (value < min_value) return FormatNumber(value) + " is below the minimum " + FormatNumber(min_value);
  if (value > max_value) return FormatNumber(value) + " is above the maximum " + FormatNumber(max_value);
  return std::nullopt;
}

double ElementMin(const ParameterSpec& spec, std::size_t i) {
  return i < spec.min_elements.size() ? spec.min_elements[i] : -std::numeric_limits<double>::infinity();
}

double ElementMax(const ParameterSpec& spec, std::size_t i) {
  return i < spec.max_elements.size() ? spec.max_elements[i] : std::numeric_limits<double>::infinity();
}

// Converts a value that passed spec.Validate() to the spec's own kind, so that requested_ and applied_ always hold
// the same alternative (Sync's copies then never change alternative, and never allocate).
ParameterValue ToKind(ParameterKind kind, const ParameterValue& value) {
  if (kind == ParameterKind::kFloat) {
    if (const std::int64_t* i = std::get_if<std::int64_t>(&value)) return static_cast<double>(*i);
  }
  if (kind == ParameterKind::kInt) {
    if (const double* d = std::get_if<double>(&value)) return static_cast<std::int64_t>(*d);
  }
  return value;
}

// Throws, with messages starting with `where`, unless the spec is self-consistent and its default is valid.
void CheckSpec(const ParameterSpec& spec, std::string_view where) {
  TB_THROW_UNLESS(!spec.name.empty(), where, ": a parameter needs a name");
  const std::string prefix = internal::Concat(where, ": parameter '", spec.name, "': ");
  switch (spec.kind) {
    case ParameterKind::kBool:
      break;
    case ParameterKind::kInt:
      TB_THROW_UNLESS(spec.min_int < spec.max_int, prefix, "min must be less than max (got min ", spec.min_int,
                      ", max ", spec.max_int, ")");
      break;
    case ParameterKind::kFloat:
      // Written as !(min < max) so that a NaN bound fails too.
      TB_THROW_UNLESS(spec.min_float < spec.max_float, prefix, "min must be less than max (got min ",
                      FormatNumber(spec.min_float), ", max ", FormatNumber(spec.max_float), ")");
      break;
    case ParameterKind::kVector: {
      const std::size_t n = spec.element_names.size();
      TB_THROW_UNLESS(n > 0, prefix, "a vector parameter needs at least one element name");
      if (const auto* values = std::get_if<std::vector<double>>(&spec.default_value)) {
        TB_THROW_UNLESS(values->size() == n, prefix, "the default has ", values->size(),
                        " elements, which doesn't match the ", n, " element names ",
                        FormatNameList(spec.element_names));
      }
      TB_THROW_UNLESS(spec.min_elements.empty() || spec.min_elements.size() == n, prefix, "min_elements has ",
                      spec.min_elements.size(), " entries, which doesn't match the ", n, " element names");
      TB_THROW_UNLESS(spec.max_elements.empty() || spec.max_elements.size() == n, prefix, "max_elements has ",
                      spec.max_elements.size(), " entries, which doesn't match the ", n, " element names");
      for (std::size_t i = 0; i < n; ++i) {
        TB_THROW_UNLESS(ElementMin(spec, i) < ElementMax(spec, i), prefix, "element '", spec.element_names[i],
                        "': min must be less than max (got min ", FormatNumber(ElementMin(spec, i)), ", max ",
                        FormatNumber(ElementMax(spec, i)), ")");
      }
      break;
    }
  }
  if (std::optional<std::string> why = spec.Validate(spec.default_value)) {
    TB_THROW(prefix, "invalid default: ", *why);
  }
}

ParameterSpec MakeSpec(std::string name, std::string description, ParameterKind kind, ParameterValue default_value) {
  ParameterSpec spec;
  spec.name = std::move(name);
  spec.description = std::move(description);
  spec.kind = kind;
  spec.default_value = std::move(default_value);
  return spec;
}

std::vector<std::string_view> NamesOf(const std::vector<ParameterSpec>& specs) {
  std::vector<std::string_view> names;
  names.reserve(specs.size());
  for (const ParameterSpec& spec : specs) names.push_back(spec.name);
  return names;
}

}  // namespace

// ---- ParameterSpec ----

ParameterSpec ParameterSpec::Bool(std::string name, std::string description, bool default_value) {
  ParameterSpec spec = MakeSpec(std::move(name), std::move(description), ParameterKind::kBool, default_value);
  CheckSpec(spec, "ParameterSpec::Bool()");
  return spec;
}

ParameterSpec ParameterSpec::Int(std::string name, std::string description, std::int64_t default_value,
                                 std::int64_t min_value, std::int64_t max_value) {
  ParameterSpec spec = MakeSpec(std::move(name), std::move(description), ParameterKind::kInt, default_value);
  spec.min_int = min_value;
  spec.max_int = max_value;
  CheckSpec(spec, "ParameterSpec::Int()");
  return spec;
}

ParameterSpec ParameterSpec::Float(std::string name, std::string description, double default_value,
                                   double min_value, double max_value) {
  ParameterSpec spec = MakeSpec(std::move(name), std::move(description), ParameterKind::kFloat, default_value);
  spec.min_float = min_value;
  spec.max_float = max_value;
  CheckSpec(spec, "ParameterSpec::Float()");
  return spec;
}

ParameterSpec ParameterSpec::Vector(std::string name, std::string description,
                                    std::vector<std::string> element_names, std::vector<double> default_value,
                                    double min_value, double max_value) {
  ParameterSpec spec =
      MakeSpec(std::move(name), std::move(description), ParameterKind::kVector, std::move(default_value));
  spec.min_elements.assign(element_names.size(), min_value);
  spec.max_elements.assign(element_names.size(), max_value);
  spec.element_names = std::move(element_names);
  CheckSpec(spec, "ParameterSpec::Vector()");
  return spec;
}

std::optional<std::string> ParameterSpec::Validate(const ParameterValue& value) const {
  const auto mismatch = [&] { return "expected " + Expectation() + ", got " + Describe(value); };
  switch (kind) {
    case ParameterKind::kBool:
      if (!std::holds_alternative<bool>(value)) return mismatch();
      return std::nullopt;
    case ParameterKind::kInt: {
      std::int64_t number = 0;
      if (const std::int64_t* i = std::get_if<std::int64_t>(&value)) {
        number = *i;
      } else if (const double* d = std::get_if<double>(&value); d != nullptr && IsIntegral(*d)) {
        number = static_cast<std::int64_t>(*d);
      } else {
        return mismatch();
      }
      if (number < min_int) return std::to_string(number) + " is below the minimum " + std::to_string(min_int);
      if (number > max_int) return std::to_string(number) + " is above the maximum " + std::to_string(max_int);
      return std::nullopt;
    }
    case ParameterKind::kFloat: {
      double number = 0.0;
      if (const double* d = std::get_if<double>(&value)) {
        number = *d;
      } else if (const std::int64_t* i = std::get_if<std::int64_t>(&value)) {
        number = static_cast<double>(*i);
      } else {
        return mismatch();
      }
      return CheckNumber(number, min_float, max_float);
    }
    case ParameterKind::kVector: {
      const auto* values = std::get_if<std::vector<double>>(&value);
      if (values == nullptr || values->size() != element_names.size()) return mismatch();
      for (std::size_t i = 0; i < values->size(); ++i) {
        if (std::optional<std::string> why = CheckNumber((*values)[i], ElementMin(*this, i), ElementMax(*this, i))) {
          return "element '" + element_names[i] + "': " + *why;
        }
      }
      return std::nullopt;
    }
  }
  TB_DEMAND(false);
}

// ---- ParameterState ----

ParameterState::ParameterState(std::string name) : name_(std::move(name)) {}

void ParameterState::Add(ParameterSpec spec, SyncFn sync) {
  const std::string where = internal::Concat("ParameterState::Add(): node '", name_, "'");
  CheckSpec(spec, where);
  TB_THROW_UNLESS(!Find(spec.name), where, ": parameter '", spec.name, "' is registered twice");
  spec.default_value = ToKind(spec.kind, spec.default_value);

  // Everything that can throw happens before the first push_back, so a failed Add leaves the state unchanged and
  // the per-parameter vectors in step.
  const std::size_t count = specs_.size() + 1;
  specs_.reserve(count);
  sync_fns_.reserve(count);
  applied_.reserve(count);
  to_notify_.reserve(count);
  ParameterValue requested = spec.default_value;
  // A copy of the default, so that a vector value already has its final length and Sync's copies reuse it.
  ParameterValue applied = spec.default_value;
  if (sync) sync(applied);

  std::lock_guard<std::mutex> lock(mutex_);
  requested_.reserve(count);
  changed_.reserve(count);
  requested_.push_back(std::move(requested));
  changed_.push_back(0);
  applied_.push_back(std::move(applied));
  to_notify_.push_back(0);
  sync_fns_.push_back(std::move(sync));
  specs_.push_back(std::move(spec));
}

std::optional<std::size_t> ParameterState::Find(std::string_view name) const {
  for (std::size_t i = 0; i < specs_.size(); ++i) {
    if (specs_[i].name == name) return i;
  }
  return std::nullopt;
}

std::size_t ParameterState::IndexOf(std::string_view function, std::string_view name) const {
  if (std::optional<std::size_t> index = Find(name)) return *index;
  TB_THROW(function, ": node '", name_, "': unknown parameter '", name, "'; the parameters are ",
           FormatNameList(NamesOf(specs_)));
}

const ParameterSpec& ParameterState::spec(std::string_view name) const {
  return specs_[IndexOf("ParameterState::spec()", name)];
}

void ParameterState::RequestLocked(std::size_t index, const ParameterValue& value) {
  if (requested_[index] == value) return;
  requested_[index] = value;
  changed_[index] = 1;
  any_changed_.store(true, std::memory_order_release);
}

void ParameterState::Set(std::string_view name, const ParameterValue& value) {
  Set({{std::string(name), value}});
}

void ParameterState::Set(const std::vector<std::pair<std::string, ParameterValue>>& values) {
  // Validate everything before touching anything: a batch is all-or-nothing (upstream applies the keys before the
  // failing one).
  std::vector<std::pair<std::size_t, ParameterValue>> checked;
  checked.reserve(values.size());
  for (const auto& [name, value] : values) {
    const std::size_t index = IndexOf(kSet, name);
    const ParameterSpec& parameter = specs_[index];
    if (std::optional<std::string> why = parameter.Validate(value)) {
      TB_THROW(kSet, ": node '", name_, "': invalid value for parameter '", name, "': ", *why);
    }
    checked.emplace_back(index, ToKind(parameter.kind, value));
  }
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& [index, value] : checked) RequestLocked(index, value);
}

ParameterValue ParameterState::Get(std::string_view name) const {
  const std::size_t index = IndexOf("ParameterState::Get()", name);
  std::lock_guard<std::mutex> lock(mutex_);
  return requested_[index];
}

std::vector<std::pair<std::string, ParameterValue>> ParameterState::GetAll() const {
  std::vector<std::pair<std::string, ParameterValue>> values;
  values.reserve(specs_.size());
  std::lock_guard<std::mutex> lock(mutex_);
  for (std::size_t i = 0; i < specs_.size(); ++i) values.emplace_back(specs_[i].name, requested_[i]);
  return values;
}

void ParameterState::ResetToDefaults() {
  std::lock_guard<std::mutex> lock(mutex_);
  for (std::size_t i = 0; i < specs_.size(); ++i) RequestLocked(i, specs_[i].default_value);
}

void ParameterState::Sync() {
  if (!any_changed_.load(std::memory_order_acquire)) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    any_changed_.store(false, std::memory_order_relaxed);
    for (std::size_t i = 0; i < specs_.size(); ++i) {
      to_notify_[i] = 0;
      if (changed_[i] == 0) continue;
      changed_[i] = 0;
      if (applied_[i] == requested_[i]) continue;  // changed and changed back within one frame
      // Same alternative and (for a vector) same length, so this copy reuses applied_[i]'s storage.
      applied_[i] = requested_[i];
      to_notify_[i] = 1;
    }
  }
  // Outside the lock: a sync function is the owner's code and may call Get or Set.
  for (std::size_t i = 0; i < specs_.size(); ++i) {
    if (to_notify_[i] != 0 && sync_fns_[i]) sync_fns_[i](applied_[i]);
  }
}

}  // namespace tb::retarget
