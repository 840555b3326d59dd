#pragma once

// A scratch folder for a test's files: fresh for each object, named after the running test (so a failed run's
// leftovers say whose they are) and removed with everything in it when the object goes — by the process that made
// it only, so a forked child that exits does not take its parent's files.

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>

#include <gtest/gtest.h>

namespace tb::testing {

class ScratchDir {
 public:
  /// Named after the running test.
  ScratchDir() : ScratchDir(CurrentTestName()) {}
  /// Named `label` (for a folder that outlives one test, e.g. a function-local static).
  explicit ScratchDir(std::string label) : owner_(::getpid()) {
    static std::atomic<int> counter{0};
    std::replace(label.begin(), label.end(), '/', '_');  // parameterised test names hold '/'
    path_ = std::filesystem::path(::testing::TempDir()) /
            ("tb_" + label + "_" + std::to_string(owner_) + "_" + std::to_string(counter++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    if (::getpid() != owner_) return;
    std::error_code ignored;  // a destructor does not throw; what is left is in the system's temporary folder
    std::filesystem::remove_all(path_, ignored);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(std::string_view name) const { return path_ / name; }
  /// `name` inside the folder, as a string (for APIs that take one).
  std::string File(std::string_view name) const { return (path_ / name).string(); }

 private:
  static std::string CurrentTestName() {
    const ::testing::TestInfo* test = ::testing::UnitTest::GetInstance()->current_test_info();
    return test == nullptr ? "no_test" : std::string(test->test_suite_name()) + "." + test->name();
  }

  pid_t owner_;
  std::filesystem::path path_;
};

}  // namespace tb::testing
