// The atomic-output rules of retarget/core/atomic_file.h: a target is replaced whole or not at all, temporaries go
// away on error, on a stop signal and (for a process that died) on the next write to the same folder.

#include "retarget/core/atomic_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/support/scratch_dir.h"

namespace tb {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class AtomicFileTest : public ::testing::Test {
 protected:
  static std::string Read(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
  }
  static void Write(const fs::path& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

  // Every entry of `dir` whose name is one of our temporaries.
  static std::vector<std::string> Temporaries(const fs::path& dir) {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (IsTemporaryName(entry.path().filename().string())) names.push_back(entry.path().filename().string());
    }
    return names;
  }

  // A process id that certainly belonged to a process that has ended (a child reaped here).
  static pid_t DeadPid() {
    const pid_t child = ::fork();
    if (child == 0) ::_exit(0);
    int status = 0;
    ::waitpid(child, &status, 0);
    return child;
  }

  tb::testing::ScratchDir dir_;
};

TEST_F(AtomicFileTest, WriteFileAtomicallyReplacesTheTargetAndLeavesNoTemporary) {
  const fs::path target = dir_ / "sub" / "out.txt";
  WriteFileAtomically(target, "first\n", "test");
  WriteFileAtomically(target, "second\n", "test");
  EXPECT_EQ(Read(target), "second\n");
  EXPECT_THAT(Temporaries(target.parent_path()), ::testing::IsEmpty());
}

TEST_F(AtomicFileTest, AnUncommittedFileLeavesTheTargetAsItWas) {
  const fs::path target = dir_ / "out.txt";
  Write(target, "old");
  {
    PendingFile file(target, "test");
    EXPECT_TRUE(fs::exists(file.temporary()));
    EXPECT_EQ(file.temporary().parent_path(), target.parent_path()) << "the rename must stay on one file system";
    Write(file.temporary(), "half-written");
  }
  EXPECT_EQ(Read(target), "old");
  EXPECT_THAT(Temporaries(dir_.path()), ::testing::IsEmpty());
}

TEST_F(AtomicFileTest, CommitOntoAFolderFailsNamingItAndRemovesTheTemporary) {
  const fs::path target = dir_ / "taken";
  fs::create_directories(target / "inner");
  PendingFile file(target, "retarget: --out");
  try {
    file.Commit();
    FAIL() << "a file was renamed over a folder";
  } catch (const std::exception& error) {
    EXPECT_THAT(error.what(), HasSubstr("retarget: --out: cannot rename"));
    EXPECT_THAT(error.what(), HasSubstr(target.string()));
  }
  EXPECT_THAT(Temporaries(dir_.path()), ::testing::IsEmpty());
}

TEST_F(AtomicFileTest, TemporaryNamesCarryTheProcessId) {
  long pid = 0;
  EXPECT_TRUE(IsTemporaryName(".out.jsonl.teleopbench-1234-7.tmp", &pid));
  EXPECT_EQ(pid, 1234);
  EXPECT_TRUE(IsTemporaryName(".a.teleopbench-1-0.tmp")) << "a one-letter target name";
  EXPECT_FALSE(IsTemporaryName("out.jsonl.teleopbench-1234-7.tmp")) << "not hidden";
  EXPECT_FALSE(IsTemporaryName(".out.jsonl.teleopbench-12a4-7.tmp"));
  EXPECT_FALSE(IsTemporaryName(".out.jsonl.teleopbench-1234.tmp"));
  EXPECT_FALSE(IsTemporaryName(".out.jsonl.teleopbench-1234-7.tmpx"));
  EXPECT_FALSE(IsTemporaryName(".out.jsonl.1234.tmp")) << "someone else's pattern";
  EXPECT_FALSE(IsTemporaryName(".teleopbench-1-0.tmp")) << "no target name";
}

TEST_F(AtomicFileTest, SweepRemovesOnlyTheTemporariesOfProcessesThatAreGone) {
  const std::string dead = std::to_string(DeadPid());
  const std::string self = std::to_string(::getpid());
  Write(dir_ / (".a.jsonl.teleopbench-" + dead + "-0.tmp"), "stale");
  fs::create_directories(dir_ / (".run.teleopbench-" + dead + "-1.tmp"));  // a stale run folder with a file
  Write(dir_ / (".run.teleopbench-" + dead + "-1.tmp") / "report.json", "{}");
  Write(dir_ / (".b.jsonl.teleopbench-" + self + "-0.tmp"), "ours, in use");
  Write(dir_ / (".c.jsonl.teleopbench-1-0.tmp"), "pid 1 is alive");
  Write(dir_ / (".d.jsonl." + dead + ".tmp"), "not our pattern");

  EXPECT_EQ(SweepStaleTemporaries(dir_.path()), 2);
  EXPECT_FALSE(fs::exists(dir_ / (".a.jsonl.teleopbench-" + dead + "-0.tmp")));
  EXPECT_FALSE(fs::exists(dir_ / (".run.teleopbench-" + dead + "-1.tmp")));
  EXPECT_TRUE(fs::exists(dir_ / (".b.jsonl.teleopbench-" + self + "-0.tmp")));
  EXPECT_TRUE(fs::exists(dir_ / ".c.jsonl.teleopbench-1-0.tmp"));
  EXPECT_TRUE(fs::exists(dir_ / (".d.jsonl." + dead + ".tmp")));
}

TEST_F(AtomicFileTest, ANewPendingFileSweepsItsFolder) {
  const fs::path stale = dir_ / (".out.jsonl.teleopbench-" + std::to_string(DeadPid()) + "-0.tmp");
  Write(stale, "left by a killed run");
  PendingFile file(dir_ / "out.jsonl", "test");
  EXPECT_FALSE(fs::exists(stale));
}

TEST_F(AtomicFileTest, PendingDirectoryReplacesAFolderAsAWhole) {
  const fs::path target = dir_ / "run";
  fs::create_directories(target);
  Write(target / "report.json", "old report");
  Write(target / "timeseries.csv", "old series");
  {
    PendingDirectory folder(target, "test");
    Write(folder.temporary() / "report.json", "new report");
  }  // not committed: the old outputs stay, both of them
  EXPECT_EQ(Read(target / "report.json"), "old report");
  EXPECT_EQ(Read(target / "timeseries.csv"), "old series");
  EXPECT_THAT(Temporaries(dir_.path()), ::testing::IsEmpty());

  PendingDirectory folder(target / "", "test");  // a trailing slash names the same folder
  Write(folder.temporary() / "report.json", "new report");
  folder.Commit();
  EXPECT_EQ(Read(target / "report.json"), "new report");
  EXPECT_FALSE(fs::exists(target / "timeseries.csv")) << "an old file survived beside the new one";
  EXPECT_THAT(Temporaries(dir_.path()), ::testing::IsEmpty());
}

TEST_F(AtomicFileTest, PendingDirectoryCreatesAMissingFolderAndRefusesAFile) {
  {
    PendingDirectory folder(dir_ / "new" / "run", "test");
    Write(folder.temporary() / "report.json", "{}");
    folder.Commit();
  }
  EXPECT_EQ(Read(dir_ / "new" / "run" / "report.json"), "{}");

  Write(dir_ / "plain", "a file");
  PendingDirectory folder(dir_ / "plain", "run: --out");
  try {
    folder.Commit();
    FAIL() << "a folder replaced a file";
  } catch (const std::exception& error) {
    EXPECT_THAT(error.what(), HasSubstr("run: --out: '" + (dir_ / "plain").string() + "' exists and is not a folder"));
  }
  EXPECT_EQ(Read(dir_ / "plain"), "a file");
  EXPECT_THROW(PendingDirectory(dir_ / ".", "test"), std::exception) << "'.' cannot be swapped out";
}

// A child process makes pending outputs, then is stopped by `signal_number`: it must die by that signal, and leave
// neither the temporary file nor the temporary folder (with a file inside) behind.
void ExpectSignalRemovesTemporaries(const fs::path& dir, int signal_number) {
  int pipe_fds[2];
  ASSERT_EQ(::pipe(pipe_fds), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(pipe_fds[0]);
    InstallTemporaryCleanupOnSignals();
    PendingFile file(dir / "out.jsonl", "child");
    PendingDirectory folder(dir / "run", "child");
    std::ofstream(folder.temporary() / "report.json") << "{}";
    const char ready = 'r';
    if (::write(pipe_fds[1], &ready, 1) != 1) ::_exit(2);
    ::pause();  // the parent's signal ends this process
    ::_exit(3);
  }
  ::close(pipe_fds[1]);
  char ready = 0;
  ASSERT_EQ(::read(pipe_fds[0], &ready, 1), 1);
  ::close(pipe_fds[0]);
  ASSERT_EQ(::kill(child, signal_number), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the child exited with " << WEXITSTATUS(status);
  EXPECT_EQ(WTERMSIG(status), signal_number);
  std::vector<std::string> left;
  for (const auto& entry : fs::directory_iterator(dir)) left.push_back(entry.path().filename().string());
  EXPECT_THAT(left, ::testing::IsEmpty());
}

TEST_F(AtomicFileTest, SigintAndSigtermRemoveThePendingTemporaries) {
  ExpectSignalRemovesTemporaries(dir_.path(), SIGINT);
  ExpectSignalRemovesTemporaries(dir_.path(), SIGTERM);
}

}  // namespace
}  // namespace tb
