#pragma once
/// \file
/// Progress lines on stderr for long CLI work: shown only when stderr is a terminal and
/// --quiet is off; redrawn in place at most every 1 % so they cost nothing.

#include <unistd.h>

#include <cstdio>
#include <string>

namespace tagnav::cli {

class Progress {
 public:
  Progress(bool quiet, std::string label)
      : enabled_(!quiet && isatty(STDERR_FILENO) != 0), label_(std::move(label)) {}
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  ~Progress() { done(); }

  /// fraction in [0, 1]; `stage` is shown after the label.
  void update(double fraction, const std::string& stage = {}) {
    if (!enabled_) return;
    const int percent = static_cast<int>(fraction * 100.0 + 0.5);
    if (percent == last_percent_ && stage == last_stage_) return;
    last_percent_ = percent;
    last_stage_ = stage;
    std::fprintf(stderr, "\r\033[K%s %s %3d%%", label_.c_str(), stage.c_str(), percent);
    std::fflush(stderr);
    open_ = true;
  }
  void done() {
    if (open_) std::fputc('\n', stderr);
    open_ = false;
  }
  /// Erases the progress line (nothing of it stays on the terminal), e.g. before an error
  /// that is reported as if the work had never started.
  void clear() {
    if (open_) std::fputs("\r\033[K", stderr);
    open_ = false;
  }

 private:
  bool enabled_;
  std::string label_;
  std::string last_stage_;
  int last_percent_ = -1;
  bool open_ = false;
};

}  // namespace tagnav::cli
