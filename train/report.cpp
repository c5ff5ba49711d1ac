#include "train/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <nlohmann/json.hpp>

#include "train/metrics.h"
#include "train/plot.h"
#include "train/run_dir.h"
#include "train/sweep.h"

namespace seac::train {
namespace {

namespace fs = std::filesystem;

// The report figures' legend, above the axes: inside them it covers a curve in
// some task.
constexpr const char* kLegend = "outside top center horizontal";

using nlohmann::json;

std::string fmt(double v, const char* f = "%.3g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// Population mean and standard deviation (numpy's default, as upstream's reports).
std::pair<double, double> mean_std(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m += x;
  m /= static_cast<double>(v.size());
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return {m, std::sqrt(s / static_cast<double>(v.size()))};
}

constexpr const char* kCurvesHeader = "algo,runs,timesteps,return_mean,return_std";
constexpr const char* kAgentsHeader = "algo,agent,runs,timesteps,return_mean,return_std";
constexpr const char* kWeightsHeader = "algo,runs,timesteps,importance_weight_mean,importance_weight_std";
constexpr const char* kRunsHeader = "task,algo,seed,state,timesteps,budget,wall_seconds,timesteps_per_second";

struct RunCost {
  double seconds = 0;
  std::int64_t timesteps = 0;
};

// Wall time of a run: the last row of its curve.csv.
RunCost run_cost(const std::string& dir) {
  RunCost c;
  const std::string path = (fs::path(dir) / "curve.csv").string();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return c;
  const MetricsTable t = read_metrics_csv(path);
  const int ts = t.column("timesteps"), wall = t.column("wall_seconds");
  if (ts < 0 || wall < 0 || t.rows.empty()) return c;
  const auto& last = t.rows.back();
  if (last[static_cast<std::size_t>(ts)]) c.timesteps = static_cast<std::int64_t>(*last[static_cast<std::size_t>(ts)]);
  if (last[static_cast<std::size_t>(wall)]) c.seconds = *last[static_cast<std::size_t>(wall)];
  return c;
}

bool has_curve(const std::string& dir) {
  const std::string path = (fs::path(dir) / "curve.csv").string();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return false;
  try {
    return read_metrics_csv(path).rows.size() >= 2;
  } catch (const std::exception&) {
    return false;
  }
}

// The rows of one of this report's own CSV files (plain fields, no quoting)
// after its header, which must be `header`; none when the file is absent.
std::vector<std::vector<std::string>> read_own_csv(const fs::path& path, const std::string& header) {
  std::vector<std::vector<std::string>> rows;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return rows;
  std::istringstream in(read_text_file(path.string()));
  const auto width = static_cast<std::size_t>(std::count(header.begin(), header.end(), ',') + 1);
  std::string line;
  for (int lineno = 1; std::getline(in, line); ++lineno) {
    if (lineno == 1) {
      if (line != header)
        throw std::runtime_error(path.string() + ":1: header '" + line + "', expected '" + header + "'");
      continue;
    }
    if (line.empty()) continue;
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
    if (line.back() == ',') f.emplace_back();
    if (f.size() != width)
      throw std::runtime_error(path.string() + ":" + std::to_string(lineno) + ": " + std::to_string(f.size()) +
                               " fields, expected " + std::to_string(width));
    rows.push_back(std::move(f));
  }
  return rows;
}

double number(const fs::path& path, const std::string& s) {
  try {
    std::size_t used = 0;
    const double d = std::stod(s, &used);
    if (used == s.size()) return d;
  } catch (const std::exception&) {
  }
  throw std::runtime_error(path.string() + ": not a number: '" + s + "'");
}

// The group whose first fields are `key` (the algorithm, and for agents-*.csv
// which agent) in an earlier report's curve CSV: the curves of runs that have
// no curve.csv on this machine (they finished before runs kept one). The
// fields after the key: runs, timesteps, mean, std.
std::optional<CurveGroup> carried_group(const fs::path& csv, const std::string& header,
                                        const std::vector<std::string>& key) {
  CurveGroup g;
  for (const auto& f : read_own_csv(csv, header)) {
    if (!std::equal(key.begin(), key.end(), f.begin())) continue;
    const std::size_t k = key.size();
    g.label = f[0];
    g.runs = static_cast<int>(number(csv, f[k]));
    g.x.push_back(number(csv, f[k + 1]));
    g.mean.push_back(number(csv, f[k + 2]));
    g.std.push_back(number(csv, f[k + 3]));
  }
  if (g.x.empty()) return std::nullopt;
  return g;
}

// A group's rows of a curve CSV: `key` (the algorithm, and for agents-*.csv
// which agent), runs, timesteps, mean, std; what carried_group reads back.
void put_rows(std::ostream& csv, const std::string& key, const CurveGroup& g) {
  for (std::size_t k = 0; k < g.x.size(); ++k)
    csv << key << "," << g.runs << "," << fmt(g.x[k], "%.0f") << "," << fmt(g.mean[k], "%.6g") << ","
        << fmt(g.std[k], "%.6g") << "\n";
}

void sort_by_label(std::vector<CurveGroup>& groups) {
  std::sort(groups.begin(), groups.end(), [](const CurveGroup& a, const CurveGroup& b) { return a.label < b.label; });
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

}  // namespace

std::string write_report(const std::string& sweep_dir) {
  const SweepDir d = read_sweep_dir(sweep_dir);
  const Experiment& e = d.experiment;
  const auto runs = expand_runs(e, sweep_dir, {}, d.budget_scale);
  const bool scaled = d.budget_scale != 1.0;
  const fs::path out = fs::path(sweep_dir) / "report";
  fs::create_directories(out);

  std::ostringstream finals_csv, table_csv, runs_csv, md;
  finals_csv << "task,algo,seed,timesteps,eval_mean,eval_std,episodes\n";
  table_csv << "task,algo,seeds_done,seeds,mean,std,paper_mean,paper_std,within_one_paper_std,budget_scale\n";
  runs_csv << kRunsHeader << "\n";

  // (task, algo) -> final evaluation means of the done seeds.
  std::map<std::pair<std::string, std::string>, std::vector<double>> finals;
  std::map<std::pair<std::string, std::string>, std::vector<std::string>> curve_dirs;
  double total_seconds = 0;
  std::int64_t total_timesteps = 0;
  int done = 0;
  // The previous report's per-run costs: what is known of the runs that
  // finished before runs kept a curve.csv.
  std::map<std::string, RunCost> previous_cost;
  for (const auto& f : read_own_csv(out / "runs.csv", kRunsHeader)) {
    RunCost c;
    c.timesteps = static_cast<std::int64_t>(number(out / "runs.csv", f[4]));
    c.seconds = number(out / "runs.csv", f[6]);
    if (c.timesteps > 0) previous_cost[f[0] + "/" + f[1] + "/" + f[2]] = c;
  }
  int carried_costs = 0;
  for (const auto& r : runs) {
    const RunStatus st = run_status(r);
    // The run's curve.csv, renewed where its metrics.csv is on this machine.
    // A run in progress may be half-way through writing a row: its older
    // curve.csv stands.
    try {
      write_run_curve(r.dir);
    } catch (const std::exception&) {
      if (st.state == RunState::kDone) throw;
    }
    RunCost c = run_cost(r.dir);
    if (c.timesteps == 0) {  // no curve.csv
      const auto it = previous_cost.find(r.key());
      if (it != previous_cost.end()) {
        c = it->second;
        ++carried_costs;
      }
    }
    total_seconds += c.seconds;
    total_timesteps += c.timesteps;
    runs_csv << r.task << "," << r.algo << "," << r.seed << "," << run_state_name(st.state) << "," << c.timesteps
             << "," << r.steps << "," << fmt(c.seconds, "%.1f") << ","
             << fmt(c.seconds > 0 ? static_cast<double>(c.timesteps) / c.seconds : 0.0, "%.0f") << "\n";
    if (has_curve(r.dir)) curve_dirs[{r.task, r.algo}].push_back(r.dir);
    if (st.state != RunState::kDone) continue;
    ++done;
    const json j = read_json_file((fs::path(r.dir) / "final-eval.json").string());
    const double m = j.at("mean").get<double>();
    finals[{r.task, r.algo}].push_back(m);
    finals_csv << r.task << "," << r.algo << "," << r.seed << "," << j.at("timesteps").get<std::int64_t>() << ","
               << fmt(m, "%.6g") << "," << fmt(j.at("std").get<double>(), "%.6g") << "," << j.at("episodes").get<int>()
               << "\n";
  }

  md << "# " << e.title << "\n\n";
  md << "Generated by `seac reproduce --report " << sweep_dir << "` from the experiment file `" << e.path << "`";
  if (scaled) md << ", **with every budget scaled by " << d.budget_scale << "** (rows marked *scaled*)";
  md << ". " << done << " of " << runs.size() << " runs are finished.\n\n";
  md << "**Protocol.** Each run trains with its task's preset and budget, then its final policy is evaluated once "
        "with `seac eval --episodes " << e.eval_episodes << "`"
     << (e.eval_greedy ? " --greedy" : " (stochastic policies, as upstream evaluates)")
     << "; the evaluation copies are seeded from the run's seed + 10000. A cell is the mean +- std (population) "
        "over the seeds finished so far of those per-seed mean returns (sum over agents). *within* means that it "
        "lies within one of the paper's standard deviations of the paper's value.\n\n";

  md << "## Table 2 side by side\n\n| task | algo | seeds | ours | paper | within |\n|---|---|---|---|---|---|\n";
  for (const auto& t : e.tasks)
    for (const auto& a : t.algos) {
      const auto it = finals.find({t.name, a});
      const auto pit = t.paper.find(a);
      std::string ours = "-", paper = "-", within = "-";
      int n = 0;
      double m = 0, s = 0;
      if (it != finals.end()) {
        n = static_cast<int>(it->second.size());
        std::tie(m, s) = mean_std(it->second);
        ours = fmt(m) + " +- " + fmt(s);
      }
      if (pit != t.paper.end()) paper = fmt(pit->second.mean) + " +- " + fmt(pit->second.std);
      if (it != finals.end() && pit != t.paper.end())
        within = std::abs(m - pit->second.mean) <= pit->second.std ? "yes" : "no";
      if (scaled && it != finals.end()) within += " (scaled)";
      md << "| " << t.name << " | " << a << " | " << n << "/" << e.seeds.size() << " | " << ours << " | " << paper
         << " | " << within << " |\n";
      table_csv << t.name << "," << a << "," << n << "," << e.seeds.size() << ","
                << (n ? fmt(m, "%.6g") : "") << "," << (n ? fmt(s, "%.6g") : "") << ","
                << (pit != t.paper.end() ? fmt(pit->second.mean, "%.6g") : "") << ","
                << (pit != t.paper.end() ? fmt(pit->second.std, "%.6g") : "") << ","
                << (it != finals.end() && pit != t.paper.end() ? within.substr(0, within.find(' ')) : "") << ","
                << d.budget_scale << "\n";
    }
  md << "\n";
  for (const auto& t : e.tasks)
    if (!t.source.empty()) md << "- " << t.name << ": " << t.source << "\n";
  // What a person found when comparing with the paper: the sweep directory's
  // FINDINGS.md, written by hand and kept across report runs, goes in as it is.
  const fs::path findings = fs::path(sweep_dir) / "FINDINGS.md";
  std::error_code fec;
  if (fs::is_regular_file(findings, fec)) {
    std::ifstream in(findings, std::ios::binary);
    if (!in) throw std::runtime_error(findings.string() + ": cannot be opened");
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) throw std::runtime_error(findings.string() + ": cannot be read");
    md << "\n## Findings\n\nFrom `" << findings.string() << "`.\n\n" << text;
    if (!text.empty() && text.back() != '\n') md << "\n";
  }
  md << "\n## Learning curves (Figures 3-5)\n\nMean training return (`return_mean` of the runs' curve.csv, "
        "from their metrics.csv) over seeds, with a band of +- one standard deviation, x-axis in timesteps.\n\n";
  // Per task, the algorithms with runs that have a curve.csv, and those
  // without: their curves come from this report's previous CSV when it has
  // them.
  const auto split_algos = [&](const ExperimentTask& t, std::vector<std::string>& dirs, std::vector<std::string>& without) {
    for (const auto& a : t.algos) {
      const auto it = curve_dirs.find({t.name, a});
      if (it != curve_dirs.end())
        dirs.insert(dirs.end(), it->second.begin(), it->second.end());
      else
        without.push_back(a);
    }
  };
  const auto carried_note = [&](const std::vector<std::string>& algos, const std::string& csv) {
    if (algos.empty()) return;
    md << "*" << join(algos) << ": carried from this report's earlier `" << csv
       << "` (those runs predate curve.csv).*\n\n";
  };
  for (const auto& t : e.tasks) {
    std::vector<std::string> dirs, without, carried;
    split_algos(t, dirs, without);
    const std::string csv_name = "curves-" + t.name + ".csv";
    PlotOptions po;
    po.runs = dirs;
    po.file = "curve.csv";
    po.out = (out / ("curves-" + t.name + ".png")).string();
    po.title = t.name + (scaled ? " (scaled budget)" : "");
    po.key = kLegend;
    try {
      std::vector<CurveGroup> groups;
      if (!dirs.empty()) groups = load_curves(po);
      for (const auto& a : without)
        if (auto g = carried_group(out / csv_name, kCurvesHeader, {a})) {
          groups.push_back(std::move(*g));
          carried.push_back(a);
        }
      if (groups.empty()) {
        md << "- " << t.name << ": no run has a curve yet.\n";
        continue;
      }
      sort_by_label(groups);
      // The curves as numbers too, kept in git with the figures.
      std::ostringstream csv;
      csv << kCurvesHeader << "\n";
      for (const auto& g : groups) put_rows(csv, g.label, g);
      write_file_atomic((out / csv_name).string(), csv.str());
      plot_groups(groups, po);
      md << "![" << t.name << "](curves-" << t.name << ".png)\n\n";
      carried_note(carried, csv_name);
    } catch (const std::exception& ex) {
      md << "- " << t.name << ": no figure (" << ex.what() << ")\n";
    }
    if (std::find(t.algos.begin(), t.algos.end(), "seac") == t.algos.end()) continue;
    const std::string wcsv = "weights-" + t.name + ".csv", wpng = "weights-" + t.name + ".png";
    PlotOptions pw = po;
    pw.metric = "importance_weight/mean";
    pw.out = (out / wpng).string();
    pw.title = t.name + ": SEAC importance weights (Figure 6)";
    const auto seac_runs = curve_dirs.find({t.name, "seac"});
    try {
      std::optional<CurveGroup> g;
      if (seac_runs != curve_dirs.end()) {
        pw.runs = seac_runs->second;
        g = load_curves(pw).at(0);
      } else {
        g = carried_group(out / wcsv, kWeightsHeader, {"seac"});
      }
      std::error_code ec;
      if (!g && fs::is_regular_file(out / wpng, ec)) {
        // Drawn before the report kept these curves as numbers: the figure stays as it is.
        md << "![" << t.name << " importance weights](" << wpng << ")\n\n*seac: this figure is kept from an "
           << "earlier report (its runs predate curve.csv).*\n\n";
        continue;
      }
      if (!g) continue;
      std::ostringstream csv;
      csv << kWeightsHeader << "\n";
      put_rows(csv, g->label, *g);
      write_file_atomic((out / wcsv).string(), csv.str());
      plot_groups({*g}, pw);
      md << "![" << t.name << " importance weights](" << wpng << ")\n\n";
      if (seac_runs == curve_dirs.end()) carried_note({"seac"}, wcsv);
    } catch (const std::exception& ex) {
      md << "- " << t.name << ": no importance-weight figure (" << ex.what() << ")\n";
    }
  }
  md << "## Best against worst agent (Figure 7)\n\nPer metrics row, the highest and the lowest of the agents' mean "
        "episode returns (`agent<i>/return`), averaged over seeds (+- one standard deviation), for each "
        "algorithm: how evenly an algorithm's agents learn.\n\n";
  for (const auto& t : e.tasks) {
    std::vector<std::string> dirs, without, carried;
    split_algos(t, dirs, without);
    const std::string csv_name = "agents-" + t.name + ".csv";
    PlotOptions pa;
    pa.runs = dirs;
    pa.file = "curve.csv";
    pa.out = (out / ("agents-" + t.name + ".png")).string();
    pa.title = t.name + ": best and worst agent (Figure 7)" + (scaled ? " (scaled budget)" : "");
    try {
      std::vector<CurveGroup> groups;
      std::ostringstream csv;
      csv << kAgentsHeader << "\n";
      for (const char* which : {"max", "min"}) {
        const bool best = which[1] == 'a';
        pa.metric = std::string("agent_return/") + which;
        std::vector<CurveGroup> these;
        if (!dirs.empty()) these = load_curves(pa);
        for (const auto& a : without)
          if (auto g = carried_group(out / csv_name, kAgentsHeader, {a, best ? "best" : "worst"})) {
            these.push_back(std::move(*g));
            if (best) carried.push_back(a);
          }
        sort_by_label(these);
        int colour = 0;
        for (CurveGroup& g : these) {
          g.colour = colour++;  // one colour per algorithm, the worst agent dashed
          g.dashed = !best;
          put_rows(csv, g.label + (best ? ",best" : ",worst"), g);
          g.label += best ? " best agent" : " worst agent";
          groups.push_back(std::move(g));
        }
      }
      if (groups.empty()) continue;
      pa.metric = "agent return";
      pa.key = kLegend;
      write_file_atomic((out / csv_name).string(), csv.str());
      plot_groups(groups, pa);
      md << "![" << t.name << " best and worst agent](agents-" << t.name << ".png)\n\n";
      carried_note(carried, csv_name);
    } catch (const std::exception& ex) {
      md << "- " << t.name << ": no best/worst agent figure (" << ex.what() << ")\n";
    }
  }
  md << "## Cost\n\n" << done << " finished runs; all runs so far: " << total_timesteps << " timesteps in "
     << fmt(total_seconds / 3600.0, "%.2f") << " h of training wall time (sum over runs; runs in parallel overlap), "
     << fmt(total_seconds > 0 ? static_cast<double>(total_timesteps) / total_seconds : 0.0, "%.0f")
     << " timesteps/s per run. Per run: `runs.csv`";
  if (carried_costs > 0)
    md << " (" << carried_costs << " of them carried from the previous report's runs.csv: those runs predate "
          "curve.csv)";
  md << ".\n";

  write_file_atomic((out / "final_evals.csv").string(), finals_csv.str());
  write_file_atomic((out / "table2.csv").string(), table_csv.str());
  write_file_atomic((out / "runs.csv").string(), runs_csv.str());
  const std::string report = (out / "REPORT.md").string();
  write_file_atomic(report, md.str());
  return report;
}

}  // namespace seac::train
