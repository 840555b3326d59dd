#pragma once

// Writing files so that nothing is ever half-written or lost.
//
// Every output goes to a temporary name in the target's own directory and is renamed over the target only once it
// is complete (rename is atomic within one file system): a reader, or a crash, sees either the old file or the new
// one. The temporary names follow one pattern, `.NAME.teleopbench-PID-N.tmp`, so that
//   - the process's own temporaries are removed if it is stopped by SIGINT, SIGTERM or SIGHUP
//     (InstallTemporaryCleanupOnSignals, which the CLI calls once), and
//   - temporaries left by a process that no longer exists (SIGKILL, a power cut) are swept from the directory the
//     next time teleopbench writes there.
//
//   tb::PendingFile out("runs/out.jsonl", "retarget: --out");   // sweeps stale temporaries, creates the temporary
//   std::ofstream(out.temporary()) << text;                     // or open it however a writer needs
//   out.Commit();                                               // rename onto the target; without it, removed
//
// A directory of outputs is swapped in as a whole the same way (PendingDirectory): the files are written into a
// temporary folder beside the target, and Commit exchanges the two folders atomically (Linux renameat2
// RENAME_EXCHANGE), so a reader never sees a new report beside an old time series.

#include <filesystem>
#include <string>
#include <string_view>

namespace tb {

/// A temporary file beside `target`, removed on destruction (and on a stop signal) unless committed. Not copyable.
class PendingFile {
 public:
  /// Sweeps stale temporaries from `target`'s directory, creates that directory if needed, and reserves a new
  /// temporary name there (created empty, O_EXCL, so that nothing else's file is ever written through).
  /// `caller` starts error messages ("retarget: --out").
  /// @throws std::exception naming the file and the OS error if the directory or the temporary cannot be created.
  PendingFile(std::filesystem::path target, std::string_view caller);
  ~PendingFile();
  PendingFile(const PendingFile&) = delete;
  PendingFile& operator=(const PendingFile&) = delete;

  const std::filesystem::path& target() const { return target_; }
  /// Where to write; exists (empty) from construction until Commit or destruction.
  const std::filesystem::path& temporary() const { return temporary_; }

  /// Makes `contents` the whole of the temporary (for outputs built in memory).
  /// @throws std::exception naming the file if it cannot be written.
  void Write(std::string_view contents);

  /// Flushes the temporary to disk (fsync) and renames it onto the target, replacing any file there.
  /// @throws std::exception naming both paths on failure (the temporary is removed).
  void Commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path temporary_;  // empty once committed
  std::string caller_;
  int cleanup_slot_ = -1;
};

/// A temporary folder beside `target`, removed with its files on destruction (and on a stop signal) unless
/// committed. Holds a flat set of files (no subfolders); not copyable.
class PendingDirectory {
 public:
  /// Sweeps stale temporaries beside `target` and creates a new, empty temporary folder there.
  /// @throws std::exception naming the folder and the OS error.
  PendingDirectory(std::filesystem::path target, std::string_view caller);
  ~PendingDirectory();
  PendingDirectory(const PendingDirectory&) = delete;
  PendingDirectory& operator=(const PendingDirectory&) = delete;

  const std::filesystem::path& target() const { return target_; }
  /// The folder to write the files into.
  const std::filesystem::path& temporary() const { return temporary_; }

  /// Puts the temporary folder in place of the target: an atomic exchange when the target exists (the old folder
  /// and its files are then removed), a rename otherwise.
  /// @throws std::exception naming both paths if the target is not a folder or cannot be replaced.
  void Commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path temporary_;
  std::string caller_;
  int cleanup_slot_ = -1;
};

/// Writes `contents` to `path` atomically (through a PendingFile), creating parent directories.
/// @throws std::exception naming the file if it cannot be written or renamed into place (the temporary is removed).
void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents, std::string_view caller);

/// A fresh name of the temporary pattern beside `target` (same folder); nothing is created. For writers that make
/// something other than a regular file (a symlink) and rename it into place themselves.
std::filesystem::path NewTemporaryPath(const std::filesystem::path& target);

/// Whether `name` (a file name, no directory) has the pattern of teleopbench's temporaries; if so, and `pid` is
/// not null, the process id it carries.
bool IsTemporaryName(std::string_view name, long* pid = nullptr);

/// Removes, from `directory`, teleopbench temporaries whose process no longer exists; returns how many. Never
/// throws: a temporary that cannot be removed is left for a later sweep.
int SweepStaleTemporaries(const std::filesystem::path& directory);

/// Installs handlers for SIGINT, SIGTERM and SIGHUP that remove this process's pending temporaries and then end
/// the process by the same signal (default action), so that its exit status still says which signal stopped it.
/// For executables: call once at start-up. Code that handles a signal itself (a recorder that stops cleanly on
/// Ctrl-C) may replace a handler for a while and put it back.
void InstallTemporaryCleanupOnSignals();

}  // namespace tb
