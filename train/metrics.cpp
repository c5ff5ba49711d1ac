#include "train/metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "sim/json_int.h"

namespace seac::train {

using nlohmann::json;

const std::vector<std::string>& loss_names() {
  static const std::vector<std::string> names = {"policy_loss",      "value_loss",      "entropy",
                                                 "seac_policy_loss", "seac_value_loss", "grad_norm"};
  return names;
}

MetricsWindow::MetricsWindow(int n) : num_agents(n) { clear(); }

void MetricsWindow::clear() {
  episodes = 0;
  return_sum = 0;
  agent_return_sum.assign(static_cast<std::size_t>(num_agents), 0.0);
  length_sum = 0;
  updates = 0;
  loss_sum.assign(loss_names().size(), std::vector<double>(static_cast<std::size_t>(num_agents), 0.0));
  loss_updates.assign(loss_names().size(), 0);
  iw_mean_sum = 0;
  iw_min = 0;
  iw_max = 0;
  iw_frac_sum = 0;
}

void MetricsWindow::add_episode(const sim::EpisodeStats& ep) {
  ++episodes;
  double total = 0;
  for (int a = 0; a < num_agents; ++a) {
    const double r = ep.returns[static_cast<std::size_t>(a)];
    agent_return_sum[static_cast<std::size_t>(a)] += r;
    total += r;
  }
  return_sum += total;
  length_sum += ep.length;
}

void MetricsWindow::add_update(const agents::UpdateStats& s) {
  if (!s.optimised) return;
  const std::vector<const std::vector<float>*> per_agent = {&s.policy_loss,      &s.value_loss,      &s.entropy,
                                                            &s.seac_policy_loss, &s.seac_value_loss, &s.grad_norm};
  for (std::size_t k = 0; k < per_agent.size(); ++k) {
    const auto& v = *per_agent[k];
    if (v.empty()) continue;  // a loss this learner does not have (IQL/SEQL: policy_loss, entropy, ...)
    ++loss_updates[k];
    for (int a = 0; a < num_agents && a < static_cast<int>(v.size()); ++a)
      loss_sum[k][static_cast<std::size_t>(a)] += v[static_cast<std::size_t>(a)];
  }
  iw_mean_sum += s.importance_weight_mean;
  iw_frac_sum += s.importance_weight_frac_above_10;
  if (updates == 0) {
    iw_min = s.importance_weight_min;
    iw_max = s.importance_weight_max;
  } else {
    iw_min = std::min<double>(iw_min, s.importance_weight_min);
    iw_max = std::max<double>(iw_max, s.importance_weight_max);
  }
  ++updates;
}

json MetricsWindow::to_json() const {
  return {{"num_agents", num_agents}, {"episodes", episodes}, {"return_sum", return_sum},
          {"agent_return_sum", agent_return_sum}, {"length_sum", length_sum}, {"updates", updates},
          {"loss_sum", loss_sum}, {"loss_updates", loss_updates}, {"iw_mean_sum", iw_mean_sum}, {"iw_min", iw_min}, {"iw_max", iw_max},
          {"iw_frac_sum", iw_frac_sum}};
}

void MetricsWindow::from_json(const json& j) {
  try {
    // Integers are checked before use (get<T>() of an out-of-range float is
    // undefined behaviour), the agent count before it sizes anything.
    const auto integer = [&j](const char* key) {
      const auto x = sim::json_integer<std::int64_t>(j.at(key));
      if (!x) throw std::runtime_error(std::string("metrics window: ") + key + " must be an integer, got " + j.at(key).dump());
      return *x;
    };
    if (integer("num_agents") != num_agents)
      throw std::runtime_error("metrics window: " + j.at("num_agents").dump() + " agents, expected " +
                               std::to_string(num_agents));
    MetricsWindow w(num_agents);
    w.episodes = integer("episodes");
    w.return_sum = j.at("return_sum").get<double>();
    w.agent_return_sum = j.at("agent_return_sum").get<std::vector<double>>();
    w.length_sum = j.at("length_sum").get<double>();
    w.updates = integer("updates");
    w.loss_sum = j.at("loss_sum").get<std::vector<std::vector<double>>>();
    // absent in checkpoints written before IQL/SEQL: every loss in every update
    if (j.contains("loss_updates")) {
      w.loss_updates.clear();
      for (const auto& x : j.at("loss_updates")) {
        const auto n = sim::json_integer<std::int64_t>(x);
        if (!n || *n < 0 || *n > w.updates) throw std::runtime_error("metrics window: bad loss_updates " + x.dump());
        w.loss_updates.push_back(*n);
      }
    } else {
      w.loss_updates.assign(loss_names().size(), w.updates);
    }
    w.iw_mean_sum = j.at("iw_mean_sum").get<double>();
    w.iw_min = j.at("iw_min").get<double>();
    w.iw_max = j.at("iw_max").get<double>();
    // absent in checkpoints written before the column existed
    w.iw_frac_sum = j.contains("iw_frac_sum") ? j.at("iw_frac_sum").get<double>() : 0.0;
    if (w.agent_return_sum.size() != static_cast<std::size_t>(num_agents) || w.loss_sum.size() != loss_names().size() ||
        w.loss_updates.size() != loss_names().size())
      throw std::runtime_error("metrics window: wrong sizes");
    for (const auto& v : w.loss_sum)
      if (v.size() != static_cast<std::size_t>(num_agents)) throw std::runtime_error("metrics window: wrong sizes");
    *this = w;
  } catch (const json::exception& e) {
    throw std::runtime_error(std::string("metrics window: ") + e.what());
  }
}

std::vector<std::string> metrics_columns(int n) {
  std::vector<std::string> c = {"timesteps", "updates", "episodes", "return_mean"};
  for (int a = 0; a < n; ++a) c.push_back("agent" + std::to_string(a) + "/return");
  c.push_back("episode_length");
  c.push_back("eval/return_mean");
  c.push_back("eval/return_std");
  for (int a = 0; a < n; ++a)
    for (const auto& l : loss_names()) c.push_back("agent" + std::to_string(a) + "/" + l);
  c.push_back("importance_weight/mean");
  c.push_back("importance_weight/min");
  c.push_back("importance_weight/max");
  c.push_back("importance_weight/frac_above_10");
  c.push_back("timesteps_per_second");
  return c;
}

std::vector<std::pair<std::string, std::optional<double>>> metrics_values(const MetricsWindow& w,
                                                                          const MetricsRow& row) {
  using opt = std::optional<double>;
  const auto cols = metrics_columns(w.num_agents);
  std::vector<opt> v;
  v.emplace_back(static_cast<double>(row.timesteps));
  v.emplace_back(static_cast<double>(row.updates));
  v.emplace_back(static_cast<double>(w.episodes));
  const bool eps = w.episodes > 0;
  const auto ne = static_cast<double>(w.episodes);
  v.push_back(eps ? opt(w.return_sum / ne) : std::nullopt);
  for (int a = 0; a < w.num_agents; ++a)
    v.push_back(eps ? opt(w.agent_return_sum[static_cast<std::size_t>(a)] / ne) : std::nullopt);
  v.push_back(eps ? opt(w.length_sum / ne) : std::nullopt);
  v.push_back(row.eval_mean);
  v.push_back(row.eval_std);
  const bool ups = w.updates > 0;
  const auto nu = static_cast<double>(w.updates);
  for (int a = 0; a < w.num_agents; ++a)
    for (std::size_t k = 0; k < loss_names().size(); ++k) {
      const auto n = static_cast<double>(w.loss_updates[k]);
      v.push_back(n > 0 ? opt(w.loss_sum[k][static_cast<std::size_t>(a)] / n) : std::nullopt);
    }
  v.push_back(ups ? opt(w.iw_mean_sum / nu) : std::nullopt);
  v.push_back(ups ? opt(w.iw_min) : std::nullopt);
  v.push_back(ups ? opt(w.iw_max) : std::nullopt);
  v.push_back(ups ? opt(w.iw_frac_sum / nu) : std::nullopt);
  v.emplace_back(row.timesteps_per_second);
  std::vector<std::pair<std::string, opt>> out;
  out.reserve(cols.size());
  for (std::size_t i = 0; i < cols.size(); ++i) out.emplace_back(cols[i], v[i]);
  return out;
}

std::string format_csv_row(const std::vector<std::pair<std::string, std::optional<double>>>& values) {
  std::string line;
  char buf[64];
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) line += ',';
    if (values[i].second) {
      std::snprintf(buf, sizeof buf, "%.9g", *values[i].second);
      line += buf;
    }
  }
  return line;
}

int MetricsTable::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return static_cast<int>(i);
  return -1;
}

MetricsTable read_metrics_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  MetricsTable t;
  std::string line;
  int lineno = 0;
  const auto split = [](const std::string& s) {
    std::vector<std::string> f;
    std::string cur;
    for (char ch : s) {
      if (ch == ',') {
        f.push_back(cur);
        cur.clear();
      } else if (ch != '\r') {
        cur += ch;
      }
    }
    f.push_back(cur);
    return f;
  };
  while (std::getline(in, line)) {
    ++lineno;
    if (lineno == 1) {
      t.columns = split(line);
      continue;
    }
    if (line.empty()) continue;
    const auto f = split(line);
    if (f.size() != t.columns.size())
      throw std::runtime_error(path + ":" + std::to_string(lineno) + ": " + std::to_string(f.size()) +
                               " fields, header has " + std::to_string(t.columns.size()));
    std::vector<std::optional<double>> row;
    for (const auto& s : f) {
      if (s.empty()) {
        row.emplace_back();
        continue;
      }
      try {
        std::size_t used = 0;
        const double d = std::stod(s, &used);
        if (used != s.size()) throw std::invalid_argument(s);
        row.emplace_back(d);
      } catch (const std::exception&) {
        throw std::runtime_error(path + ":" + std::to_string(lineno) + ": not a number: '" + s + "'");
      }
    }
    t.rows.push_back(std::move(row));
  }
  if (lineno == 0) throw std::runtime_error(path + ": empty file (no header)");
  return t;
}

std::string curve_csv(const MetricsTable& t, std::size_t max_rows) {
  if (max_rows < 1) throw std::runtime_error("curve_csv: max_rows must be >= 1");
  const int ts = t.column("timesteps"), rate = t.column("timesteps_per_second");
  std::vector<int> cols = {ts, t.column("return_mean")};
  if (cols[0] < 0) throw std::runtime_error("metrics: no timesteps column");
  if (cols[1] < 0) throw std::runtime_error("metrics: no return_mean column");
  for (int a = 0; t.column("agent" + std::to_string(a) + "/return") >= 0; ++a)
    cols.push_back(t.column("agent" + std::to_string(a) + "/return"));
  if (t.column("importance_weight/mean") >= 0) cols.push_back(t.column("importance_weight/mean"));
  std::string out;
  for (int c : cols) out += t.columns[static_cast<std::size_t>(c)] + ",";
  out += "wall_seconds\n";
  const std::size_t n = t.rows.size();
  const std::size_t k = (n + max_rows - 1) / max_rows;
  double wall = 0, prev = 0;
  char buf[32];
  for (std::size_t i = 0; i < n; ++i) {
    const auto& row = t.rows[i];
    const auto& x = row[static_cast<std::size_t>(ts)];
    if (x) {
      if (rate >= 0) {
        const auto& r = row[static_cast<std::size_t>(rate)];
        if (r && *r > 0) wall += (*x - prev) / *r;
      }
      prev = *x;
    }
    if ((i + 1) % k != 0 && i + 1 != n) continue;
    for (int c : cols) {
      const auto& v = row[static_cast<std::size_t>(c)];
      if (v) {
        std::snprintf(buf, sizeof buf, "%.9g", *v);
        out += buf;
      }
      out += ',';
    }
    std::snprintf(buf, sizeof buf, "%.3f", wall);
    out += buf;
    out += '\n';
  }
  return out;
}

}  // namespace seac::train
