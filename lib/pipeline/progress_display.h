// Progress (lib/progress.h) shown to a person: on a terminal one bar per stage with its counts and
// the time left, redrawn in place; elsewhere (a log file, a pipe, CI) one plain line when a stage
// starts and one when it finishes, so that a log stays short.
#pragma once

#include <map>
#include <mutex>
#include <ostream>
#include <string>
#include <string_view>

#include "lib/progress.h"
#include "lib/timing.h"

namespace plumb::pipeline {

struct ProgressDisplayOptions {
  bool terminal = false;           // Redraw a bar in place (stderr is a TTY); else plain lines.
  int bar_width = 28;              // Bar length [characters].
  double redraw_interval_s = 0.1;  // Least time between two redraws of a bar [s].

  std::string Check() const;  // Empty when valid.
};

// Thread-safe: stages may report from several workers at once. A stage starts with its first
// report (or a report of done = 0 after it finished) and finishes with done = total; reports of
// a finished stage are ignored (workers' counts may arrive out of order).
class ProgressDisplay {
 public:
  ProgressDisplay(std::ostream* out, const ProgressDisplayOptions& options);
  ProgressDisplay(const ProgressDisplay&) = delete;
  ProgressDisplay& operator=(const ProgressDisplay&) = delete;
  ~ProgressDisplay();  // Ends a bar still open.

  // The callback to hand to the pipeline's options; valid while this display lives.
  Progress Callback();

  void Report(std::string_view stage, int done, int total);

 private:
  struct Stage {
    Clock::time_point start;
    bool finished = false;
  };
  void DrawBar(const std::string& stage, int done, int total, const Stage& state);
  void EndBar();

  std::ostream* out_;
  ProgressDisplayOptions options_;
  std::mutex mutex_;
  std::map<std::string, Stage, std::less<>> stages_;
  bool bar_open_ = false;  // A bar is on the current line (terminal only).
  Clock::time_point last_draw_;
};

// "12.3 s", "4:05" (minutes and seconds), "1:02:03": a duration for people.
std::string FormatDuration(double seconds);

}  // namespace plumb::pipeline
