#pragma once

// One status line on stderr that rewrites itself while a long command works (run's sim time, tune's evaluations),
// shared so that every command's progress looks and behaves the same:
//   - only when stderr is a terminal: a log, a pipe or a test sees none of it (commands print their own summary);
//   - throttled (10 lines a second by default), so a fast loop pays one clock read per call in between;
//   - each line replaces the last (carriage return, then erase to the end of the line), and Clear() leaves the
//     terminal as it was, for the summary that follows.
// Nothing here allocates: a line is formatted into a fixed buffer, so a per-tick caller stays allocation-free.

#include <chrono>
#include <cstdarg>

namespace tb::cli {

class ProgressLine {
 public:
  static constexpr std::chrono::milliseconds kDefaultInterval{100};

  /// Enabled when stderr is a terminal (isatty).
  explicit ProgressLine(std::chrono::milliseconds min_interval = kDefaultInterval);
  /// Clears the line if one is shown.
  ~ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  bool enabled() const { return enabled_; }
  /// True when a line should be shown now: enabled, and the interval has passed since the last one.
  bool Due() const;
  /// Shows the printf-formatted line in place of the last (cut at 255 characters), if enabled. Call it when Due().
  void Show(const char* format, ...) __attribute__((format(printf, 2, 3)));
  /// Erases the line shown, if any.
  void Clear();

  /// The time left at a constant rate: `elapsed_s` for `fraction_done` of the work (0 when nothing is done yet).
  static double EtaSeconds(double elapsed_s, double fraction_done);

 private:
  bool enabled_;
  bool shown_ = false;
  std::chrono::milliseconds min_interval_;
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace tb::cli
