// teleopbench: the command-line front end, a thin main over the tb::cli commands. The only place in teleopbench
// that catches exceptions (besides the tests): each subcommand throws, and this prints one line and chooses the
// exit code: 0 success (and --help, --version), 2 a usage error (CLI11's parse errors and tb::cli::UsageError),
// 3 a run that failed its scenario's pass criteria (tb::cli::CriteriaFailed), 1 every other error.

#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <string>

#include "retarget/core/atomic_file.h"
#include "retarget/core/error.h"
#include "sim/cli/device_commands.h"
#include "sim/cli/recording_commands.h"
#include "sim/cli/render_command.h"
#include "sim/cli/retarget_command.h"
#include "sim/cli/run_command.h"
#include "sim/cli/test_command.h"
#include "sim/cli/tune_command.h"
#include "sim/cli/usage.h"

namespace {

// CLI11's own parse errors, in the same one-line form as ours.
std::string FailureMessage(const CLI::App* /*app*/, const CLI::Error& error) {
  return std::string("teleopbench: error: ") + error.what() + " (run 'teleopbench --help' for usage)\n";
}

}  // namespace

int main(int argc, char** argv) {
  // A stop signal must not leave a command's temporary files behind (see retarget/core/atomic_file.h).
  tb::InstallTemporaryCleanupOnSignals();
  CLI::App app("teleopbench: Isaac Teleop's retargeting engine in C++, and a testbench for it", "teleopbench");
  const std::string version = std::string("teleopbench ") + TB_VERSION;
  app.set_version_flag("--version", version);
  app.require_subcommand(1);
  app.failure_message(FailureMessage);
  // One file per subcommand; each adds itself here.
  tb::cli::AddRetargetCommand(app);
  tb::cli::AddRunCommand(app);
  tb::cli::AddTestCommand(app);  // after run: scenarios are checked against run's flags
  tb::cli::AddTuneCommand(app);
  tb::cli::AddDeviceCommands(app);
  tb::cli::AddRecordingCommands(app);
  tb::cli::AddRenderCommand(app);
  // CLI11 gives a version flag to one app, not to its subcommands: `teleopbench run --version` prints the same line.
  for (CLI::App* command : app.get_subcommands([](CLI::App*) { return true; })) {
    command->set_version_flag("--version", version);
  }

  try {
    // Subcommand callbacks run inside parse(), so a command's exceptions arrive here too.
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help and --version
    app.exit(e);  // prints the one-line message through FailureMessage
    return tb::cli::kExitUsage;
  } catch (const tb::cli::UsageError& e) {
    std::fprintf(stderr, "teleopbench: error: %s (run 'teleopbench --help' for usage)\n", e.what());
    return tb::cli::kExitUsage;
  } catch (const tb::cli::CriteriaFailed& e) {
    std::fprintf(stderr, "teleopbench: FAIL: %s\n", e.what());
    return tb::cli::kExitCriteriaFailed;
  } catch (const std::exception& e) {  // tb::Error, and what is not ours (std::bad_alloc): one form for tools
    std::fprintf(stderr, "teleopbench: error: %s\n", e.what());
    return tb::cli::kExitError;
  }
  return 0;
}
