#pragma once

// Child teleopbench processes: `test` runs each scenario and `tune` each evaluation as `teleopbench run ...` in its
// own process, so that every run has its own model, data and graph and the runs share nothing but the machine.

#include <sys/types.h>

#include <filesystem>
#include <string>
#include <vector>

namespace tb::cli {

/// Starts this teleopbench binary with `args` (the words after the program name), its stdout and stderr appended
/// to `log`, its stdin /dev/null. @throws std::exception naming the command if it cannot start.
pid_t StartSelf(const std::vector<std::string>& args, const std::filesystem::path& log);

/// The exit status of a finished child: its exit code, or 128 + the signal that ended it.
int ExitCodeOf(int wait_status);

/// Waits for child `pid` (retrying on EINTR); its ExitCodeOf. @throws std::exception if `pid` is not a child.
int WaitForChild(pid_t pid);

}  // namespace tb::cli
