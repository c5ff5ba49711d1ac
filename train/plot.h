// Learning curves of several runs with gnuplot: runs grouped by algorithm
// (and environment when runs differ in it), mean across seeds with a shaded
// band of +- one standard deviation.
#pragma once

#include <string>
#include <vector>

namespace seac::train {

struct PlotOptions {
  std::vector<std::string> runs;        // run directories
  std::string file = "metrics.csv";     // the file read in each (the sweep report: curve.csv)
  std::string out = "curves.png";       // PNG path
  // A metrics.csv column, or `agent_return/max` / `agent_return/min`: per
  // row, the best / worst agent's mean episode return (the agent<i>/return
  // columns; the paper's Figure 7).
  std::string metric = "return_mean";
  std::string title;                    // default: the environment id(s)
  int width = 1000, height = 600;
  std::string key = "left top";         // gnuplot legend position
};

struct CurveGroup {
  std::string label;
  int runs = 0;
  std::vector<double> x, mean, std;
  int colour = -1;      // palette index (-1: the group's position)
  bool dashed = false;  // a dashed line (no band)
};

// Groups the runs and averages them on the timesteps where every run of a
// group has a value (linear interpolation between each run's rows, over the
// range all of them cover). Throws std::runtime_error naming the bad run.
std::vector<CurveGroup> load_curves(const PlotOptions& o);

// Writes the PNG with gnuplot (pngcairo); throws on failure.
void plot_runs(const PlotOptions& o);
// The same for groups already loaded (labels as given); `o.runs[0]` names
// the environment when `o.title` is empty.
void plot_groups(const std::vector<CurveGroup>& groups, const PlotOptions& o);

}  // namespace seac::train
