// teleopbench: the command-line front end, a thin main over the tb::cli commands. The only place in teleopbench
// that catches exceptions (besides the tests): each subcommand throws, and this prints one line and chooses the
// exit code.

#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <string>

#include "retarget/core/error.h"
#include "sim/cli/device_commands.h"
#include "sim/cli/recording_commands.h"
#include "sim/cli/retarget_command.h"
#include "sim/cli/run_command.h"

namespace {

constexpr int kExitError = 1;

// CLI11's own parse errors, in the same one-line form as ours.
std::string FailureMessage(const CLI::App* /*app*/, const CLI::Error& error) {
  return std::string("teleopbench: error: ") + error.what() + " (run 'teleopbench --help' for usage)\n";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("teleopbench: Isaac Teleop's retargeting engine in C++, and a testbench for it", "teleopbench");
  app.set_version_flag("--version", std::string("teleopbench ") + TB_VERSION);
  app.require_subcommand(1);
  app.failure_message(FailureMessage);
  // One file per subcommand; each adds itself here.
  tb::cli::AddRetargetCommand(app);
  tb::cli::AddRunCommand(app);
  tb::cli::AddDeviceCommands(app);
  tb::cli::AddRecordingCommands(app);

  try {
    // Subcommand callbacks run inside parse(), so a command's exceptions arrive here too.
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);  // also --help and --version, with exit code 0
  } catch (const tb::Error& e) {
    std::fprintf(stderr, "teleopbench: error: %s\n", e.what());
    return kExitError;
  } catch (const std::exception& e) {  // not ours (e.g. std::bad_alloc): same form, so tools can parse it
    std::fprintf(stderr, "teleopbench: error: %s\n", e.what());
    return kExitError;
  }
  return 0;
}
