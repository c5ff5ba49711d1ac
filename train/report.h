// `seac reproduce --report DIR`: the sweep's results beside the paper's.
//
//   DIR/report/REPORT.md        Table 2 side by side, figures, cost, protocol
//   DIR/report/table2.csv       task, algo, seeds, mean, std, paper mean/std, within one paper std
//   DIR/report/final_evals.csv  one row per finished run
//   DIR/report/runs.csv         one row per run: state, timesteps, wall seconds, timesteps/s
//   DIR/report/curves-<task>.png        training return, mean +- std over seeds, per algorithm
//   DIR/report/curves-<task>.csv        the same curves as numbers
//   DIR/report/agents-<task>.{png,csv}  best and worst agent per algorithm (Figure 7)
//   DIR/report/weights-<task>.{png,csv} SEAC's importance-weight mean over training (Figure 6)
//
// The figures are drawn from each run's curve.csv (renewed from its
// metrics.csv where that is on this machine; see write_run_curve), so a clean
// clone of a sweep's committed results reports the same. An algorithm whose
// runs have no curve.csv (they finished before runs kept one) keeps its
// curves from the report's previous CSV files, and its runs their costs from
// the previous runs.csv; REPORT.md says where it does.
#pragma once

#include <string>

namespace seac::train {

// Writes the report from whatever has finished so far; returns the path of
// REPORT.md. Throws std::runtime_error naming the sweep directory or file.
std::string write_report(const std::string& sweep_dir);

}  // namespace seac::train
