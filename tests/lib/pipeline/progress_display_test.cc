#include "lib/pipeline/progress_display.h"

#include <gtest/gtest.h>

#include <sstream>
#include <thread>
#include <vector>

namespace plumb::pipeline {
namespace {

int Count(const std::string& text, const std::string& part) {
  int n = 0;
  for (size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++n;
  return n;
}

// Not a terminal: exactly one line when a stage starts and one when it finishes, whatever the
// number of reports in between and the threads they come from.
TEST(ProgressDisplayTest, PlainLinesOnePerStageStartAndFinish) {
  std::ostringstream out;
  {
    ProgressDisplay display(&out, ProgressDisplayOptions());
    const Progress progress = display.Callback();
    progress("features", 0, 400);
    std::vector<std::thread> workers;
    std::atomic<int> done{0};
    for (int t = 0; t < 4; ++t) {
      workers.emplace_back([&] {
        for (int k = 0; k < 100; ++k) progress("features", ++done, 400);
      });
    }
    for (std::thread& w : workers) w.join();
    progress("features", 400, 400);  // A late duplicate of the finish.
    progress("alignment", 0, 1);
    progress("alignment", 1, 1);
    progress("matching", 0, 0);  // Nothing to do: finished at once.
  }
  const std::string text = out.str();
  EXPECT_EQ(Count(text, "\n"), 5) << text;
  EXPECT_EQ(text.rfind("features: started (400 to do)\nfeatures: done 400/400 in ", 0), 0u) << text;
  EXPECT_EQ(Count(text, "alignment: started (1 to do)\nalignment: done 1/1 in "), 1) << text;
  EXPECT_EQ(Count(text, "matching: done 0/0 in "), 1) << text;
  EXPECT_EQ(Count(text, "\r"), 0);
}

// A terminal: the bar is redrawn in place (carriage return, clear line) and ends with a newline
// when the stage finishes; the counts and the bar's filling follow the reports.
TEST(ProgressDisplayTest, TerminalBarRedrawnInPlace) {
  std::ostringstream out;
  ProgressDisplayOptions options;
  options.terminal = true;
  options.bar_width = 10;
  options.redraw_interval_s = 0;  // Draw every report.
  {
    ProgressDisplay display(&out, options);
    display.Report("pairs", 0, 4);
    display.Report("pairs", 2, 4);
    display.Report("pairs", 4, 4);
    display.Report("warp", 0, 3);
    display.Report("warp", 1, 3);
  }  // Left open: the destructor ends the line.
  const std::string text = out.str();
  EXPECT_NE(text.find("\r\033[Kpairs [..........] 0/4"), std::string::npos) << text;
  EXPECT_NE(text.find("\r\033[Kpairs [#####.....] 2/4  "), std::string::npos) << text;
  EXPECT_NE(text.find(" left"), std::string::npos) << text;
  EXPECT_NE(text.find("\r\033[Kpairs [##########] 4/4  "), std::string::npos) << text;
  EXPECT_NE(text.find("\r\033[Kwarp [###.......] 1/3"), std::string::npos) << text;
  EXPECT_EQ(Count(text, "\n"), 2) << text;
  EXPECT_EQ(text.back(), '\n');
}

TEST(ProgressDisplayTest, Durations) {
  EXPECT_EQ(FormatDuration(0), "0.0 s");
  EXPECT_EQ(FormatDuration(12.34), "12.3 s");
  EXPECT_EQ(FormatDuration(245), "4:05");
  EXPECT_EQ(FormatDuration(3723), "1:02:03");
  EXPECT_EQ(FormatDuration(-1), "0.0 s");
  EXPECT_EQ(ProgressDisplayOptions().Check(), "");
  ProgressDisplayOptions bad;
  bad.bar_width = 0;
  EXPECT_NE(bad.Check(), "");
}

}  // namespace
}  // namespace plumb::pipeline
