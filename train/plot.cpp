#include "train/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "train/metrics.h"
#include "train/run_dir.h"

namespace seac::train {
namespace {

namespace fs = std::filesystem;

struct Series {
  std::vector<double> x, y;
};

double interp(const Series& s, double x) {
  const auto it = std::lower_bound(s.x.begin(), s.x.end(), x);
  if (it == s.x.end()) return s.y.back();
  const auto i = static_cast<std::size_t>(it - s.x.begin());
  if (s.x[i] == x || i == 0) return s.y[i];
  const double t = (x - s.x[i - 1]) / (s.x[i] - s.x[i - 1]);
  return s.y[i - 1] + t * (s.y[i] - s.y[i - 1]);
}

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("''") : std::string(1, c);
  return q + "'";
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace

std::vector<CurveGroup> load_curves(const PlotOptions& o) {
  if (o.runs.empty()) throw std::runtime_error("plot: no run directories given");
  struct Run {
    std::string algo, env;
    Series s;
  };
  std::vector<Run> runs;
  for (const auto& dir : o.runs) {
    const auto cfg = read_json_file((fs::path(dir) / "config.json").string());
    Run r;
    try {
      r.algo = cfg.at("algo").get<std::string>();
      r.env = cfg.at("env").at("id").get<std::string>();
    } catch (const nlohmann::json::exception& e) {
      throw std::runtime_error(dir + "/config.json: " + e.what());
    }
    const MetricsTable t = read_metrics_csv((fs::path(dir) / o.file).string());
    const int xi = t.column("timesteps");
    if (xi < 0) throw std::runtime_error(dir + "/" + o.file + ": no timesteps column");
    // The columns a row's value comes from: one, or every agent's return.
    const bool best = o.metric == "agent_return/max", worst = o.metric == "agent_return/min";
    std::vector<int> cols;
    if (best || worst) {
      for (int a = 0; t.column("agent" + std::to_string(a) + "/return") >= 0; ++a)
        cols.push_back(t.column("agent" + std::to_string(a) + "/return"));
      if (cols.empty()) throw std::runtime_error(dir + "/" + o.file + ": no agent<i>/return columns");
    } else {
      cols.push_back(t.column(o.metric));
      if (cols[0] < 0) throw std::runtime_error(dir + "/" + o.file + ": no column '" + o.metric + "'");
    }
    for (const auto& row : t.rows) {
      const auto& x = row[static_cast<std::size_t>(xi)];
      std::optional<double> y;
      for (int c : cols) {
        const auto& v = row[static_cast<std::size_t>(c)];
        if (!v || !std::isfinite(*v)) {
          y.reset();
          break;
        }
        y = !y ? *v : best ? std::max(*y, *v) : std::min(*y, *v);
      }
      if (x && y) {
        r.s.x.push_back(*x);
        r.s.y.push_back(*y);
      }
    }
    if (r.s.x.empty()) throw std::runtime_error(dir + "/" + o.file + ": no values of '" + o.metric + "'");
    runs.push_back(std::move(r));
  }
  bool many_envs = false;
  for (const auto& r : runs) many_envs = many_envs || r.env != runs[0].env;
  std::map<std::string, std::vector<const Run*>> groups;
  for (const auto& r : runs) groups[many_envs ? r.algo + " (" + r.env + ")" : r.algo].push_back(&r);
  std::vector<CurveGroup> out;
  for (const auto& [label, members] : groups) {
    double lo = -INFINITY, hi = INFINITY;
    for (const Run* r : members) {
      lo = std::max(lo, r->s.x.front());
      hi = std::min(hi, r->s.x.back());
    }
    std::vector<double> xs;
    for (const Run* r : members)
      for (double x : r->s.x)
        if (x >= lo && x <= hi) xs.push_back(x);
    std::sort(xs.begin(), xs.end());
    xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
    if (xs.empty())
      throw std::runtime_error("plot: runs of '" + label + "' share no timestep range");
    CurveGroup g;
    g.label = label;
    g.runs = static_cast<int>(members.size());
    for (double x : xs) {
      double sum = 0, sq = 0;
      for (const Run* r : members) sum += interp(r->s, x);
      const double m = sum / static_cast<double>(members.size());
      for (const Run* r : members) sq += (interp(r->s, x) - m) * (interp(r->s, x) - m);
      g.x.push_back(x);
      g.mean.push_back(m);
      g.std.push_back(std::sqrt(sq / static_cast<double>(members.size())));
    }
    out.push_back(std::move(g));
  }
  return out;
}

void plot_runs(const PlotOptions& o) { plot_groups(load_curves(o), o); }

void plot_groups(const std::vector<CurveGroup>& groups, const PlotOptions& o) {
  std::string title = o.title;
  if (title.empty()) {
    const auto cfg = read_json_file((fs::path(o.runs[0]) / "config.json").string());
    title = cfg.at("env").at("id").get<std::string>();
  }
  const fs::path out = fs::absolute(o.out);
  const fs::path data_dir = out.string() + ".data";
  fs::create_directories(data_dir);
  std::string plot_cmd;
  static const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2"};
  for (std::size_t gi = 0; gi < groups.size(); ++gi) {
    const auto& g = groups[gi];
    const fs::path f = data_dir / ("group" + std::to_string(gi) + ".dat");
    std::ofstream d(f);
    for (std::size_t i = 0; i < g.x.size(); ++i)
      d << g.x[i] << " " << g.mean[i] << " " << g.mean[i] - g.std[i] << " " << g.mean[i] + g.std[i] << "\n";
    if (!d) throw std::runtime_error("plot: cannot write " + f.string());
    const std::size_t ci = g.colour >= 0 ? static_cast<std::size_t>(g.colour) : gi;
    const std::string c = colours[ci % (sizeof colours / sizeof *colours)];
    if (!plot_cmd.empty()) plot_cmd += ", \\\n  ";
    if (!g.dashed)
      plot_cmd += quote(f.string()) + " using 1:3:4 with filledcurves fs transparent solid 0.25 noborder lc rgb '" +
                  c + "' notitle, \\\n  ";
    plot_cmd += quote(f.string()) + " using 1:2 with lines lw 2 " + (g.dashed ? "dt 2 " : "") + "lc rgb '" + c +
                "' title " + quote(g.label + " (" + std::to_string(g.runs) + (g.runs == 1 ? " run)" : " runs)"));
  }
  const fs::path script = data_dir / "plot.gp";
  {
    std::ofstream s(script);
    s << "set terminal pngcairo size " << o.width << "," << o.height << " enhanced font 'Sans,11'\n"
      << "set output " << quote(out.string()) << "\n"
      << "set title " << quote(title) << " noenhanced\n"
      << "set xlabel 'timesteps'\nset ylabel " << quote(o.metric) << " noenhanced\n"
      << "set key " << o.key << " noenhanced\nset grid\nset format x '%.1s%c'\n"
      << "plot " << plot_cmd << "\n";
    if (!s) throw std::runtime_error("plot: cannot write " + script.string());
  }
  const std::string cmd = "gnuplot " + shell_quote(script.string()) + " 2>" + shell_quote((data_dir / "gnuplot.err").string());
  const int rc = std::system(cmd.c_str());
  if (rc != 0) {
    std::string err;
    try {
      err = read_text_file((data_dir / "gnuplot.err").string());
    } catch (const std::exception&) {
    }
    if (const auto nl = err.find('\n'); nl != std::string::npos) err = err.substr(0, nl);
    throw std::runtime_error("plot: gnuplot failed (exit " + std::to_string(rc) + "): " + err +
                             " (script kept in " + script.string() + ")");
  }
  fs::remove_all(data_dir);
}

}  // namespace seac::train
