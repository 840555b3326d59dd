#include "sim/cli/progress_line.h"

#include <unistd.h>

#include <cstdio>

namespace tb::cli {

ProgressLine::ProgressLine(std::chrono::milliseconds min_interval)
    : enabled_(::isatty(STDERR_FILENO) != 0), min_interval_(min_interval) {}

ProgressLine::~ProgressLine() { Clear(); }

bool ProgressLine::Due() const {
  return enabled_ && (!shown_ || std::chrono::steady_clock::now() - last_ >= min_interval_);
}

void ProgressLine::Show(const char* format, ...) {
  if (!enabled_) return;
  char text[256];
  va_list arguments;
  va_start(arguments, format);
  std::vsnprintf(text, sizeof(text), format, arguments);
  va_end(arguments);
  std::fprintf(stderr, "\r%s\033[K", text);  // erase what a longer previous line left
  std::fflush(stderr);
  shown_ = true;
  last_ = std::chrono::steady_clock::now();
}

void ProgressLine::Clear() {
  if (!shown_) return;
  std::fputs("\r\033[K", stderr);
  std::fflush(stderr);
  shown_ = false;
}

double ProgressLine::EtaSeconds(double elapsed_s, double fraction_done) {
  if (!(fraction_done > 0.0) || fraction_done >= 1.0) return 0.0;
  return elapsed_s * (1.0 - fraction_done) / fraction_done;
}

}  // namespace tb::cli
