#include "retarget/core/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <system_error>

#include "retarget/core/error.h"

namespace tb {
namespace {

constexpr std::string_view kTemporaryMarker = ".teleopbench-";
constexpr std::string_view kTemporarySuffix = ".tmp";

// ---- The list of this process's pending temporaries, read by the signal handler ---------------------------------
//
// A signal handler may only call async-signal-safe functions, so the list is a fixed array of fixed-size paths with
// an atomic state per slot: no allocation, no lock. When every slot is taken, a temporary is simply not listed: a
// stop signal then leaves it behind for the next sweep.

constexpr int kCleanupSlots = 32;
constexpr std::size_t kMaxCleanupPath = 4096;

enum SlotState : int { kFree = 0, kFilling = 1, kListed = 2 };

struct CleanupSlot {
  std::atomic<int> state{kFree};
  bool is_directory = false;
  char path[kMaxCleanupPath] = {};
};

std::array<CleanupSlot, kCleanupSlots> g_cleanup_slots;

int ListForCleanup(const std::filesystem::path& temporary, bool is_directory) {
  std::error_code error;
  const std::string path = std::filesystem::absolute(temporary, error).string();  // the handler must not depend on
  if (error || path.size() >= kMaxCleanupPath) return -1;                          // the working directory
  for (int i = 0; i < kCleanupSlots; ++i) {
    CleanupSlot& slot = g_cleanup_slots[static_cast<std::size_t>(i)];
    int expected = kFree;
    if (!slot.state.compare_exchange_strong(expected, kFilling, std::memory_order_acquire)) continue;
    std::memcpy(slot.path, path.c_str(), path.size() + 1);
    slot.is_directory = is_directory;
    slot.state.store(kListed, std::memory_order_release);
    return i;
  }
  return -1;
}

void Unlist(int& slot) {
  if (slot >= 0) g_cleanup_slots[static_cast<std::size_t>(slot)].state.store(kFree, std::memory_order_release);
  slot = -1;
}

// Removes the files of a flat folder, then the folder, with system calls only (async-signal-safe: no opendir, which
// allocates). Unlinking while reading the folder can make getdents skip entries, so it reads again until a pass
// removes nothing.
void RemoveFlatDirectoryFromSignalHandler(const char* path) {
  for (int pass = 0; pass < 8; ++pass) {
    const int fd = ::open(path, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) return;
    bool removed_any = false;
    alignas(8) char buffer[4096];
    for (;;) {
      const long bytes = ::syscall(SYS_getdents64, fd, buffer, sizeof(buffer));
      if (bytes <= 0) break;
      for (long offset = 0; offset < bytes;) {
        // struct linux_dirent64: u64 d_ino, s64 d_off, u16 d_reclen, u8 d_type, char d_name[] (getdents64(2)).
        unsigned short record_length = 0;
        std::memcpy(&record_length, buffer + offset + 16, sizeof(record_length));
        const char* name = buffer + offset + 19;
        const bool dot = name[0] == '.' && (name[1] == '\0' || (name[1] == '.' && name[2] == '\0'));
        if (!dot && ::unlinkat(fd, name, 0) == 0) removed_any = true;
        offset += record_length;
      }
    }
    ::close(fd);
    if (::rmdir(path) == 0 || !removed_any) return;
  }
}

extern "C" void RemoveTemporariesAndStop(int signal_number) {
  for (int i = kCleanupSlots - 1; i >= 0; --i) {  // newest first: a folder's files before the folder
    const CleanupSlot& slot = g_cleanup_slots[static_cast<std::size_t>(i)];
    if (slot.state.load(std::memory_order_acquire) != kListed) continue;
    if (slot.is_directory) {
      RemoveFlatDirectoryFromSignalHandler(slot.path);
    } else {
      ::unlink(slot.path);
    }
  }
  // Back to the default action and raise again, so that the process ends as that signal says (exit status 128 + N
  // for a shell). Set explicitly rather than relying on SA_RESETHAND: code that swapped the handler out and back with
  // std::signal may have dropped that flag.
  ::signal(signal_number, SIG_DFL);
  ::raise(signal_number);
}

// ---- Names ------------------------------------------------------------------------------------------------------

std::filesystem::path DirectoryOf(const std::filesystem::path& target) {
  const std::filesystem::path parent = target.parent_path();
  return parent.empty() ? std::filesystem::path(".") : parent;
}

}  // namespace

std::filesystem::path NewTemporaryPath(const std::filesystem::path& target) {
  // Unique per process and per call, so that concurrent writers (threads or processes) never share a temporary.
  static std::atomic<std::uint64_t> counter{0};
  return DirectoryOf(target) / ("." + target.filename().string() + std::string(kTemporaryMarker) +
                                std::to_string(::getpid()) + "-" +
                                std::to_string(counter.fetch_add(1, std::memory_order_relaxed)) +
                                std::string(kTemporarySuffix));
}

namespace {

bool AllDigits(std::string_view text) {
  if (text.empty()) return false;
  for (const char c : text) {
    if (c < '0' || c > '9') return false;
  }
  return true;
}

void CreateDirectoryOf(const std::filesystem::path& target, const std::string& caller) {
  const std::filesystem::path directory = DirectoryOf(target);
  std::error_code error;
  std::filesystem::create_directories(directory, error);
  TB_THROW_UNLESS(!error, caller, ": cannot create the folder '", directory.string(), "' for '", target.string(),
                  "': ", error.message());
}

}  // namespace

bool IsTemporaryName(std::string_view name, long* pid) {
  // .NAME.teleopbench-PID-N.tmp
  if (name.size() < 2 || name.front() != '.' || !name.ends_with(kTemporarySuffix)) return false;
  const std::size_t marker = name.rfind(kTemporaryMarker);
  if (marker == std::string_view::npos || marker < 2) return false;
  const std::string_view numbers =
      name.substr(marker + kTemporaryMarker.size(),
                  name.size() - kTemporarySuffix.size() - marker - kTemporaryMarker.size());
  const std::size_t dash = numbers.find('-');
  if (dash == std::string_view::npos) return false;
  const std::string_view pid_text = numbers.substr(0, dash);
  if (!AllDigits(pid_text) || pid_text.size() > 9 || !AllDigits(numbers.substr(dash + 1))) return false;
  if (pid != nullptr) *pid = std::stol(std::string(pid_text));
  return true;
}

int SweepStaleTemporaries(const std::filesystem::path& directory) {
  int removed = 0;
  std::error_code error;
  std::filesystem::directory_iterator it(directory, error);
  if (error) return 0;
  const long self = ::getpid();
  for (; it != std::filesystem::directory_iterator(); it.increment(error)) {
    if (error) break;
    long pid = 0;
    if (!IsTemporaryName(it->path().filename().string(), &pid) || pid == self || pid <= 0) continue;
    // kill(pid, 0) probes without signalling; only ESRCH proves the owner is gone (EPERM: alive, someone else's).
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;
    std::error_code ignored;
    if (std::filesystem::remove_all(it->path(), ignored) > 0) ++removed;
  }
  return removed;
}

void InstallTemporaryCleanupOnSignals() {
  struct sigaction action {};
  action.sa_handler = RemoveTemporariesAndStop;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESETHAND;
  for (const int signal_number : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(signal_number, &action, nullptr);
}

// ---- PendingFile ------------------------------------------------------------------------------------------------

PendingFile::PendingFile(std::filesystem::path target, std::string_view caller)
    : target_(std::move(target)), caller_(caller) {
  CreateDirectoryOf(target_, caller_);
  SweepStaleTemporaries(DirectoryOf(target_));
  temporary_ = NewTemporaryPath(target_);
  cleanup_slot_ = ListForCleanup(temporary_, /*is_directory=*/false);  // listed first: a signal in between is covered
  // O_EXCL: never write through someone else's file; 0666 so that the umask decides, as for any new file.
  const int fd = ::open(temporary_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) {
    const int error = errno;
    Unlist(cleanup_slot_);
    TB_THROW(caller_, ": cannot create the temporary file '", temporary_.string(), "' for '", target_.string(),
             "': ", std::strerror(error));
  }
  ::close(fd);
}

PendingFile::~PendingFile() {
  if (temporary_.empty()) return;
  ::unlink(temporary_.c_str());
  Unlist(cleanup_slot_);
}

void PendingFile::Write(std::string_view contents) {
  TB_DEMAND(!temporary_.empty());
  std::ofstream out(temporary_, std::ios::binary | std::ios::trunc);
  out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
  out.close();
  TB_THROW_UNLESS(!out.fail(), caller_, ": cannot write '", temporary_.string(), "' for '", target_.string(), "': ",
                  std::strerror(errno));
}

void PendingFile::Commit() {
  TB_DEMAND(!temporary_.empty());
  const auto fail = [this](const std::string& what, int error) {
    ::unlink(temporary_.c_str());
    Unlist(cleanup_slot_);
    const std::string temporary = std::exchange(temporary_, {}).string();
    TB_THROW(caller_, ": cannot ", what, " '", temporary, "' for '", target_.string(), "': ", std::strerror(error));
  };
  // Data on disk before the rename makes it visible: a crash right after must not leave an empty file in place.
  const int fd = ::open(temporary_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail("reopen", errno);
  if (::fsync(fd) != 0) {
    const int error = errno;
    ::close(fd);
    fail("flush", error);
  }
  ::close(fd);
  if (std::rename(temporary_.c_str(), target_.c_str()) != 0) fail("rename", errno);
  Unlist(cleanup_slot_);
  temporary_.clear();
}

// ---- PendingDirectory -------------------------------------------------------------------------------------------

PendingDirectory::PendingDirectory(std::filesystem::path target, std::string_view caller)
    : target_(std::move(target)), caller_(caller) {
  while (!target_.empty() && !target_.has_filename()) target_ = target_.parent_path();  // "runs/out/" -> "runs/out"
  TB_THROW_UNLESS(!target_.empty() && target_.filename() != "." && target_.filename() != "..", caller_,
                  ": '", target_.string(), "' cannot be replaced as a whole; name a folder of its own");
  CreateDirectoryOf(target_, caller_);
  SweepStaleTemporaries(DirectoryOf(target_));
  temporary_ = NewTemporaryPath(target_);
  cleanup_slot_ = ListForCleanup(temporary_, /*is_directory=*/true);
  if (::mkdir(temporary_.c_str(), 0777) != 0) {
    const int error = errno;
    Unlist(cleanup_slot_);
    TB_THROW(caller_, ": cannot create the temporary folder '", temporary_.string(), "' for '", target_.string(),
             "': ", std::strerror(error));
  }
}

PendingDirectory::~PendingDirectory() {
  if (temporary_.empty()) return;
  std::error_code ignored;
  std::filesystem::remove_all(temporary_, ignored);
  Unlist(cleanup_slot_);
}

void PendingDirectory::Commit() {
  TB_DEMAND(!temporary_.empty());
  std::error_code error;
  const std::filesystem::file_status status = std::filesystem::symlink_status(target_, error);
  if (!std::filesystem::exists(status)) {
    TB_THROW_UNLESS(std::rename(temporary_.c_str(), target_.c_str()) == 0, caller_, ": cannot rename '",
                    temporary_.string(), "' to '", target_.string(), "': ", std::strerror(errno));
  } else {
    TB_THROW_UNLESS(std::filesystem::is_directory(status), caller_, ": '", target_.string(),
                    "' exists and is not a folder");
    // One atomic step: afterwards the target holds the new files and the temporary name the old ones.
    if (::renameat2(AT_FDCWD, temporary_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) != 0) {
      TB_THROW(caller_, ": cannot exchange '", temporary_.string(), "' with '", target_.string(),
               "': ", std::strerror(errno), " (the file system must support renameat2 RENAME_EXCHANGE)");
    }
  }
  // From here the temporary name holds the old folder, if any: removing it is all that is left.
  std::filesystem::remove_all(temporary_, error);
  Unlist(cleanup_slot_);
  temporary_.clear();
}

// ---- One file at once -------------------------------------------------------------------------------------------

void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents, std::string_view caller) {
  PendingFile file(path, caller);
  file.Write(contents);
  file.Commit();
}

}  // namespace tb
