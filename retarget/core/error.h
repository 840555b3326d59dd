#pragma once

// Error reporting for teleopbench.
//
// Configuration and I/O problems throw tb::Error, whose message starts with the function that noticed and names
// the file, node, joint or port involved. Per-frame, expected outcomes are never thrown: they are status values.

#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

namespace tb {

/// The one exception type teleopbench throws for invalid configuration or input.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

namespace internal {

/// Concatenates streamable values into one string; used to build error messages.
template <typename... Parts>
std::string Concat(Parts&&... parts) {
  std::ostringstream out;
  (out << ... << std::forward<Parts>(parts));
  return out.str();
}

[[noreturn]] void AbortWithMessage(const char* file, int line, const char* condition);

}  // namespace internal

/// Formats a list of names as "[a, b, c]" for messages that list the valid choices.
template <typename Range>
std::string FormatNameList(const Range& names) {
  std::string out = "[";
  bool first = true;
  for (const auto& name : names) {
    if (!first) out += ", ";
    out += std::string_view(name);
    first = false;
  }
  out += "]";
  return out;
}

}  // namespace tb

/// Throws tb::Error built from the remaining arguments unless `condition` holds. For user input and preconditions.
#define TB_THROW_UNLESS(condition, ...)                                  \
  do {                                                                   \
    if (!(condition)) throw ::tb::Error(::tb::internal::Concat(__VA_ARGS__)); \
  } while (false)

/// Throws tb::Error built from the arguments.
#define TB_THROW(...) throw ::tb::Error(::tb::internal::Concat(__VA_ARGS__))

/// Aborts unless an internal invariant holds. Always on; for our own bugs, never for user input.
#define TB_DEMAND(condition)                                                     \
  do {                                                                           \
    if (!(condition)) ::tb::internal::AbortWithMessage(__FILE__, __LINE__, #condition); \
  } while (false)
