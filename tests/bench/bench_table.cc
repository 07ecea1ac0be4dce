#include "tests/bench/bench_table.h"

#include <cmath>
#include <cstdio>
#include <limits>

namespace plumb::bench {

void MedianCollector::ReportRuns(const std::vector<Run>& runs) {
  for (const Run& run : runs) {
    const bool median = run.run_type == Run::RT_Aggregate && run.aggregate_name == "median";
    const bool single = run.run_type == Run::RT_Iteration && run.repetitions <= 1;
    if (!median && !single) continue;
    entries_.push_back({run.run_name.str(), run.GetAdjustedRealTime(), run.GetAdjustedCPUTime(),
                        benchmark::GetTimeUnitString(run.time_unit)});
  }
  ConsoleReporter::ReportRuns(runs);
}

double MedianCollector::MedianOf(const std::string& benchmark, bool real_time) const {
  for (const Entry& e : entries_)
    if (e.name == benchmark) return real_time ? e.median_real : e.median_cpu;
  return std::numeric_limits<double>::quiet_NaN();
}

std::string MedianCollector::UnitOf(const std::string& benchmark) const {
  for (const Entry& e : entries_)
    if (e.name == benchmark) return e.unit;
  return "";
}

int RunWithTargets(int argc, char** argv, const std::string& title,
                   const std::vector<Target>& targets) {
  std::vector<char*> args(argv, argv + argc);
  std::string repetitions = "--benchmark_repetitions=5";
  bool has_repetitions = false;
  for (int i = 1; i < argc; ++i)
    has_repetitions |= std::string(argv[i]).rfind("--benchmark_repetitions", 0) == 0;
  if (!has_repetitions) args.push_back(repetitions.data());
  int count = static_cast<int>(args.size());
  benchmark::Initialize(&count, args.data());
  MedianCollector collector;
  benchmark::RunSpecifiedBenchmarks(&collector);
  benchmark::Shutdown();

  std::printf("\n## %s (medians)\n\n", title.c_str());
  std::printf("| benchmark | target | median | median / target | reference |\n");
  std::printf("|---|---:|---:|---:|---|\n");
  for (const Target& t : targets) {
    const double median = collector.MedianOf(t.benchmark, t.real_time);
    const std::string unit = collector.UnitOf(t.benchmark);
    char target_text[64] = "-", ratio_text[64] = "-", median_text[64] = "not run";
    if (t.target > 0) {  // A benchmark that did not run has no unit to print.
      std::snprintf(target_text, sizeof target_text, "<= %.0f%s%s", t.target,
                    unit.empty() ? "" : " ", unit.c_str());
    }
    if (std::isfinite(median)) {
      std::snprintf(median_text, sizeof median_text, "%.1f %s (%s)", median, unit.c_str(),
                    t.real_time ? "wall" : "cpu");
      if (t.target > 0) std::snprintf(ratio_text, sizeof ratio_text, "%.2f", median / t.target);
    }
    std::printf("| %s | %s | %s | %s | %s |\n", t.benchmark.c_str(), target_text, median_text,
                ratio_text, t.reference.c_str());
  }
  return 0;
}

}  // namespace plumb::bench
