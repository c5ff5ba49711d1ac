// Training metrics: the accumulators between two metrics rows and the
// metrics.csv columns.
//
// metrics.csv columns, in order (N agents):
//   timesteps, updates, episodes            counters at the row (episodes: finished since the last row)
//   return_mean                             mean total episode return (sum over agents) of those episodes
//   agent<i>/return                         mean per-agent episode return
//   episode_length                          mean episode length
//   eval/return_mean, eval/return_std       evaluation at this row (empty if none)
//   agent<i>/{policy_loss, value_loss, entropy, seac_policy_loss, seac_value_loss, grad_norm}
//                                           means over the updates since the last row that
//                                           have the loss (empty where none has: IQL/SEQL
//                                           report value_loss, seac_value_loss and grad_norm;
//                                           updates before their warm-up is done are not counted)
//   importance_weight/{mean, min, max}      mean of per-update means, min of mins, max of maxes
//   importance_weight/frac_above_10         share of the weights above 10 (before any is_clip),
//                                           mean over the updates (equal sample counts)
//   timesteps_per_second                    WALL CLOCK: throughput since the previous row; the
//                                           only column that differs between runs of one seed
// Empty fields mean "no value" (e.g. no episode finished since the last row).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "agents/learner.h"
#include "sim/vector_env.h"

namespace seac::train {

// Per-agent loss names of UpdateStats, in column order.
const std::vector<std::string>& loss_names();

struct MetricsWindow {
  explicit MetricsWindow(int num_agents = 0);

  void add_episode(const sim::EpisodeStats& ep);
  void add_update(const agents::UpdateStats& s);
  void clear();

  int num_agents = 0;
  std::int64_t episodes = 0;
  double return_sum = 0;
  std::vector<double> agent_return_sum;
  double length_sum = 0;
  std::int64_t updates = 0;
  std::vector<std::vector<double>> loss_sum;  // [loss][agent]
  std::vector<std::int64_t> loss_updates;     // [loss]: updates that reported it (the column's divisor)
  double iw_mean_sum = 0, iw_min = 0, iw_max = 0, iw_frac_sum = 0;

  nlohmann::json to_json() const;
  void from_json(const nlohmann::json& j);  // throws std::runtime_error
};

struct MetricsRow {
  std::int64_t timesteps = 0, updates = 0;
  std::optional<double> eval_mean, eval_std;
  double timesteps_per_second = 0;
};

// Column names for `num_agents` agents.
std::vector<std::string> metrics_columns(int num_agents);
// One row's values as (column, value) pairs; absent values are std::nullopt.
std::vector<std::pair<std::string, std::optional<double>>> metrics_values(const MetricsWindow& w,
                                                                          const MetricsRow& row);
// Formats a CSV line (no newline); numbers with %.9g, absent values empty.
std::string format_csv_row(const std::vector<std::pair<std::string, std::optional<double>>>& values);

// A parsed metrics.csv: header and rows of optional numbers.
struct MetricsTable {
  std::vector<std::string> columns;
  std::vector<std::vector<std::optional<double>>> rows;
  // Index of a column, or -1.
  int column(const std::string& name) const;
};
// Reads metrics.csv; throws std::runtime_error naming the file and line.
MetricsTable read_metrics_csv(const std::string& path);

// A run's curve.csv: the part of its metrics.csv that a sweep report plots,
// small enough to keep in git beside final-eval.json (metrics.csv is not).
// Columns: timesteps, return_mean, agent<i>/return, importance_weight/mean
// (where metrics.csv has it), then wall_seconds (3 decimals): the training wall time up to
// the row, summed over every row of metrics.csv (timesteps since the previous
// row over its timesteps_per_second). Rows: every k-th of metrics.csv and
// always its last, k the smallest that keeps at most `max_rows`. Throws
// std::runtime_error when `t` has no timesteps or no return_mean column.
constexpr std::size_t kCurveRows = 500;
std::string curve_csv(const MetricsTable& t, std::size_t max_rows = kCurveRows);

}  // namespace seac::train
