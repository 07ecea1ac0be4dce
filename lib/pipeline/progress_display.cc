#include "lib/pipeline/progress_display.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace plumb::pipeline {

std::string ProgressDisplayOptions::Check() const {
  if (bar_width < 1) return "bar_width must be >= 1";
  if (!(redraw_interval_s >= 0)) return "redraw_interval_s must be >= 0";
  return "";
}

std::string FormatDuration(double seconds) {
  seconds = std::max(0.0, seconds);
  char text[32];
  if (seconds < 60) {
    std::snprintf(text, sizeof text, "%.1f s", seconds);
    return text;
  }
  const long whole = std::lround(seconds);
  if (whole < 3600) {
    std::snprintf(text, sizeof text, "%ld:%02ld", whole / 60, whole % 60);
  } else {
    std::snprintf(text, sizeof text, "%ld:%02ld:%02ld", whole / 3600, whole / 60 % 60, whole % 60);
  }
  return text;
}

ProgressDisplay::ProgressDisplay(std::ostream* out, const ProgressDisplayOptions& options)
    : out_(out), options_(options) {}

ProgressDisplay::~ProgressDisplay() {
  std::lock_guard<std::mutex> lock(mutex_);
  EndBar();
}

Progress ProgressDisplay::Callback() {
  return [this](std::string_view stage, int done, int total) { Report(stage, done, total); };
}

void ProgressDisplay::Report(std::string_view stage, int done, int total) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = stages_.find(stage);
  // Workers' reports may arrive out of order: only done = 0 starts a finished stage again.
  const bool starts = it == stages_.end() || (it->second.finished && done == 0 && total > 0);
  if (it == stages_.end()) it = stages_.emplace(std::string(stage), Stage()).first;
  Stage& state = it->second;
  const Clock::time_point now = Clock::now();
  if (starts) {
    state.start = now;
    state.finished = false;
  }
  if (state.finished) return;  // A late report of a stage already shown as done.
  const bool finishes = done >= total;
  if (options_.terminal) {
    if (starts || finishes ||
        std::chrono::duration<double>(now - last_draw_).count() >= options_.redraw_interval_s) {
      DrawBar(it->first, done, total, state);
      last_draw_ = now;
    }
    if (finishes) EndBar();
  } else if (starts && !finishes) {
    *out_ << it->first << ": started (" << total << " to do)\n" << std::flush;
  }
  if (finishes) {
    if (!options_.terminal) {
      *out_ << it->first << ": done " << done << "/" << total << " in "
            << FormatDuration(SecondsSince(state.start)) << "\n"
            << std::flush;
    }
    state.finished = true;
  }
}

void ProgressDisplay::DrawBar(const std::string& stage, int done, int total, const Stage& state) {
  const double fraction = total > 0 ? std::clamp(static_cast<double>(done) / total, 0.0, 1.0) : 1;
  const int filled = static_cast<int>(fraction * options_.bar_width);
  const double elapsed = SecondsSince(state.start);
  std::string line = "\r\033[K" + stage + " [" + std::string(filled, '#') +
                     std::string(options_.bar_width - filled, '.') + "] " + std::to_string(done) +
                     "/" + std::to_string(total);
  if (done >= total) {
    line += "  " + FormatDuration(elapsed);
  } else if (done > 0) {
    line += "  " + FormatDuration(elapsed / done * (total - done)) + " left";
  }
  *out_ << line << std::flush;
  bar_open_ = true;
}

void ProgressDisplay::EndBar() {
  if (!bar_open_) return;
  *out_ << "\n" << std::flush;
  bar_open_ = false;
}

}  // namespace plumb::pipeline
