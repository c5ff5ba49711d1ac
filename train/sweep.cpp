#include "train/sweep.h"

#include <fcntl.h>
#include <fnmatch.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <iostream>
#include <set>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include "agents/hyperparams.h"
#include "train/metrics.h"
#include "train/presets.h"
#include "train/run_dir.h"

namespace seac::train {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

[[noreturn]] void bad(const std::string& path, const std::string& field, const std::string& what) {
  throw std::runtime_error(path + ": " + field + ": " + what);
}

bool safe_name(const std::string& s) {
  if (s.empty() || s.size() > 100 || s == "." || s == "..") return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.')) return false;
  return true;
}

void check_keys(const toml::table& t, const std::set<std::string>& allowed, const std::string& path,
                const std::string& where) {
  for (const auto& [k, v] : t) {
    (void)v;
    const std::string key(k.str());
    if (!allowed.count(key)) {
      std::string valid;
      for (const auto& a : allowed) valid += (valid.empty() ? "" : ", ") + a;
      bad(path, where + key, "unknown key (valid: " + valid + ")");
    }
  }
}

std::vector<std::string> string_array(const toml::node* n, const std::string& path, const std::string& field) {
  std::vector<std::string> out;
  if (!n) return out;
  const toml::array* a = n->as_array();
  if (!a) bad(path, field, "must be an array of strings");
  for (const auto& x : *a) {
    const auto s = x.value<std::string>();
    if (!s) bad(path, field, "must be an array of strings");
    out.push_back(*s);
  }
  return out;
}

std::int64_t positive_int(const toml::node* n, const std::string& path, const std::string& field) {
  const auto v = n ? n->value<std::int64_t>() : std::nullopt;
  if (!v || *v <= 0) bad(path, field, "must be a positive integer");
  return *v;
}

bool pid_alive(long pid) { return pid > 0 && (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM); }

std::string last_line(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return "";
  const std::string text = read_text_file(path);
  std::istringstream in(text);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

std::atomic<int> g_stop{0};
extern "C" void sweep_signal(int) { g_stop.store(1); }

}  // namespace

std::string SweepRun::key() const { return task + "/" + algo + "/" + std::to_string(seed); }

Experiment parse_experiment(const std::string& text, const std::string& path) {
  toml::table root;
  try {
    root = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw std::runtime_error(path + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) + ": " +
                             std::string(e.description()));
  }
  Experiment ex;
  ex.path = path;
  ex.text = text;
  check_keys(root, {"title", "seeds", "eval_episodes", "eval_greedy", "task"}, path, "");
  ex.title = root["title"].value_or(std::string("experiments"));
  const toml::array* seeds = root["seeds"].as_array();
  if (!seeds || seeds->empty()) bad(path, "seeds", "must be a non-empty array of integers");
  std::set<std::int64_t> seen_seeds;
  for (const auto& s : *seeds) {
    const auto v = s.value<std::int64_t>();
    if (!v || *v < 0) bad(path, "seeds", "must be integers >= 0");
    if (!seen_seeds.insert(*v).second) bad(path, "seeds", "seed " + std::to_string(*v) + " appears twice");
    ex.seeds.push_back(*v);
  }
  if (root.contains("eval_episodes")) {
    const auto n = positive_int(root.get("eval_episodes"), path, "eval_episodes");
    if (n > 100000) bad(path, "eval_episodes", "at most 100000");
    ex.eval_episodes = static_cast<int>(n);
  }
  if (root.contains("eval_greedy")) {
    const auto g = root["eval_greedy"].value<bool>();
    if (!g) bad(path, "eval_greedy", "must be true or false");
    ex.eval_greedy = *g;
  }
  const toml::array* tasks = root["task"].as_array();
  if (!tasks || tasks->empty()) bad(path, "task", "needs at least one [[task]] table");
  std::set<std::string> names;
  for (std::size_t i = 0; i < tasks->size(); ++i) {
    const toml::table* t = (*tasks)[i].as_table();
    const std::string where = "task[" + std::to_string(i) + "]";
    if (!t) bad(path, where, "must be a table");
    check_keys(*t, {"name", "preset", "steps", "algos", "set", "paper", "source"}, path, where + ".");
    ExperimentTask task;
    task.preset = (*t)["preset"].value_or(std::string());
    if (task.preset.empty()) bad(path, where + ".preset", "missing");
    try {
      task.steps = find_preset(task.preset).steps;
    } catch (const std::exception& e) {
      bad(path, where + ".preset", e.what());
    }
    task.name = (*t)["name"].value_or(task.preset);
    if (!safe_name(task.name)) bad(path, where + ".name", "'" + task.name + "' must be letters, digits, '-', '_' or '.'");
    if (!names.insert(task.name).second) bad(path, where + ".name", "'" + task.name + "' appears twice");
    if (t->contains("steps")) {
      task.steps = positive_int(t->get("steps"), path, where + ".steps");
      task.steps_given = true;
    }
    task.algos = string_array(t->get("algos"), path, where + ".algos");
    if (task.algos.empty()) task.algos = {"seac", "iac", "snac"};
    for (const auto& a : task.algos) {
      try {
        (void)agents::parse_algo(a);
      } catch (const std::exception& e) {
        bad(path, where + ".algos", e.what());
      }
    }
    task.sets = string_array(t->get("set"), path, where + ".set");
    for (const auto& s : task.sets)
      if (s.find('=') == std::string::npos) bad(path, where + ".set", "'" + s + "' is not key=value");
    task.source = (*t)["source"].value_or(std::string());
    if (const toml::node* p = t->get("paper")) {
      const toml::table* pt = p->as_table();
      if (!pt) bad(path, where + ".paper", "must be a table algo = [mean, std]");
      for (const auto& [k, v] : *pt) {
        const std::string algo(k.str());
        const toml::array* mv = v.as_array();
        const auto mean = mv && mv->size() == 2 ? (*mv)[0].value<double>() : std::nullopt;
        const auto sd = mv && mv->size() == 2 ? (*mv)[1].value<double>() : std::nullopt;
        if (!mean || !sd || *sd < 0) bad(path, where + ".paper." + algo, "must be [mean, std] with std >= 0");
        task.paper[algo] = PaperValue{*mean, *sd};
      }
    }
    ex.tasks.push_back(std::move(task));
  }
  return ex;
}

Experiment load_experiment(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw std::runtime_error(path + ": no such experiment file");
  return parse_experiment(read_text_file(path), path);
}

std::vector<SweepRun> expand_runs(const Experiment& e, const std::string& out_dir,
                                  const std::vector<std::string>& only, double budget_scale) {
  if (!(budget_scale > 0) || budget_scale > 1.0)
    throw std::runtime_error("--budget-scale: must be in (0, 1], got " + std::to_string(budget_scale));
  std::vector<SweepRun> runs;
  std::vector<int> hits(only.size(), 0);
  for (const auto& t : e.tasks)
    for (const auto& a : t.algos)
      for (auto s : e.seeds) {
        SweepRun r;
        r.task = t.name;
        r.algo = a;
        r.seed = s;
        r.preset = t.preset;
        // Without a task budget, IQL/SEQL take their preset's own (train/presets.h).
        std::int64_t steps = t.steps;
        if (!t.steps_given && agents::is_q_learner(agents::parse_algo(a)) && find_preset(t.preset).q_steps > 0)
          steps = find_preset(t.preset).q_steps;
        r.steps = std::max<std::int64_t>(1, std::llround(static_cast<double>(steps) * budget_scale));
        r.sets = t.sets;
        r.eval_episodes = e.eval_episodes;
        r.eval_greedy = e.eval_greedy;
        r.dir = (fs::path(out_dir) / t.name / a / ("seed" + std::to_string(s))).string();
        bool keep = only.empty();
        for (std::size_t i = 0; i < only.size(); ++i)
          if (::fnmatch(only[i].c_str(), r.key().c_str(), 0) == 0) {
            keep = true;
            ++hits[i];
          }
        if (keep) runs.push_back(std::move(r));
      }
  for (std::size_t i = 0; i < only.size(); ++i)
    if (hits[i] == 0)
      throw std::runtime_error("--only " + only[i] + ": matches no run (runs are TASK/ALGO/SEED, e.g. " +
                               e.tasks[0].name + "/" + e.tasks[0].algos[0] + "/" + std::to_string(e.seeds[0]) +
                               ")");
  return runs;
}

const char* run_state_name(RunState s) {
  switch (s) {
    case RunState::kMissing: return "missing";
    case RunState::kRunning: return "running";
    case RunState::kInterrupted: return "interrupted";
    case RunState::kTrained: return "trained";
    case RunState::kFailed: return "failed";
    case RunState::kDone: return "done";
  }
  return "?";
}

RunStatus run_status(const SweepRun& r) {
  RunStatus st;
  std::error_code ec;
  const fs::path dir(r.dir);
  const std::string eval = (dir / "final-eval.json").string();
  if (fs::is_regular_file(eval, ec)) {
    try {
      const json j = read_json_file(eval);
      char buf[64];
      std::snprintf(buf, sizeof buf, "eval %.4g +- %.3g", j.at("mean").get<double>(), j.at("std").get<double>());
      st.state = RunState::kDone;
      st.detail = buf;
      st.timesteps = j.at("timesteps").get<std::int64_t>();
      return st;
    } catch (const std::exception& e) {
      st.state = RunState::kFailed;
      st.detail = std::string("unreadable final-eval.json: ") + e.what();
      return st;
    }
  }
  const std::string lock = r.dir + ".lock";
  if (fs::is_regular_file(lock, ec)) {
    long pid = 0;
    try {
      pid = std::stol(read_text_file(lock));
    } catch (const std::exception&) {
    }
    if (pid_alive(pid) && pid != static_cast<long>(::getpid())) {
      st.state = RunState::kRunning;
      st.detail = "pid " + std::to_string(pid);
    }
  }
  if (fs::is_regular_file(dir / "checkpoints" / "latest.json", ec)) {
    try {
      st.timesteps = read_json_file((dir / "checkpoints" / "latest.json").string()).at("timesteps").get<std::int64_t>();
      const json cfg = read_json_file((dir / "config.json").string());
      const auto spu = cfg.at("steps_per_update").get<std::int64_t>();
      if (st.state != RunState::kRunning)
        st.state = st.timesteps + spu > r.steps ? RunState::kTrained : RunState::kInterrupted;
    } catch (const std::exception& e) {
      if (st.state != RunState::kRunning) {
        st.state = RunState::kFailed;
        st.detail = e.what();
      }
      return st;
    }
  } else if (st.state != RunState::kRunning && fs::exists(dir, ec)) {
    st.state = RunState::kInterrupted;  // before its first checkpoint: starts again
  }
  if (st.state != RunState::kRunning && fs::is_regular_file(r.dir + ".failed", ec)) {
    st.state = RunState::kFailed;
    st.detail = last_line(r.dir + ".failed");
  }
  return st;
}

namespace {

// What decides a run's result: its preset, budget, hyperparameters and evaluation.
json run_signature(const SweepRun& r) {
  return json{{"preset", r.preset}, {"steps", r.steps}, {"sets", r.sets}, {"eval_episodes", r.eval_episodes},
              {"eval_greedy", r.eval_greedy}};
}

}  // namespace

void prepare_sweep_dir(const Experiment& e, const std::string& out_dir, double budget_scale) {
  const std::string meta = (fs::path(out_dir) / "sweep.json").string();
  const json record = json{{"format", "seac-sweep-1"}, {"experiment", e.path}, {"experiment_text", e.text},
                           {"budget_scale", budget_scale}};
  std::error_code ec;
  if (fs::is_regular_file(meta, ec)) {
    const SweepDir old = read_sweep_dir(out_dir);
    if (old.budget_scale != budget_scale)
      throw std::runtime_error(out_dir + " was started with --budget-scale " + std::to_string(old.budget_scale) +
                               ", not " + std::to_string(budget_scale));
    // Tasks and seeds may be added, and titles, paper values and sources may
    // change; a run both files define must be the same run once it has
    // started (its directory exists). One that never started holds no result
    // and takes the new definition.
    std::map<std::string, json> before;
    for (const auto& r : expand_runs(old.experiment, out_dir, {}, budget_scale)) before[r.key()] = run_signature(r);
    for (const auto& r : expand_runs(e, out_dir, {}, budget_scale)) {
      const auto it = before.find(r.key());
      if (it != before.end() && it->second != run_signature(r) && fs::exists(r.dir, ec))
        throw std::runtime_error(out_dir + " was started with another definition of " + r.key() + " (" +
                                 it->second.dump() + ") than " + e.path + " gives (" + run_signature(r).dump() +
                                 "); use another --out");
    }
    if (old.experiment.text == e.text) return;
  } else {
    fs::create_directories(out_dir);
  }
  write_file_atomic(meta, record.dump(2) + "\n");
}

SweepDir read_sweep_dir(const std::string& out_dir) {
  const std::string meta = (fs::path(out_dir) / "sweep.json").string();
  std::error_code ec;
  if (!fs::is_regular_file(meta, ec))
    throw std::runtime_error(out_dir + ": not a sweep directory (no sweep.json; start one with seac reproduce --out " +
                             out_dir + ")");
  const json j = read_json_file(meta);
  if (!j.is_object() || j.value("format", "") != "seac-sweep-1" || !j.contains("experiment_text") ||
      !j["experiment_text"].is_string())
    throw std::runtime_error(meta + ": not a seac-sweep-1 file");
  SweepDir d;
  d.experiment = parse_experiment(j["experiment_text"].get<std::string>(), j.value("experiment", meta));
  d.budget_scale = j.value("budget_scale", 1.0);
  return d;
}

namespace {

struct Active {
  std::size_t run = 0;
  bool evaluating = false;
};

pid_t spawn(const std::string& binary, const std::vector<std::string>& args, const std::string& out,
            bool append_out, const std::string& err) {
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("reproduce: fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | (append_out ? O_APPEND : O_TRUNC), 0644);
    const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (o < 0 || e < 0) ::_exit(126);
    ::dup2(o, 1);
    ::dup2(e, 2);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(binary.c_str()));
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(binary.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

}  // namespace

bool write_run_curve(const std::string& dir) {
  const std::string metrics = (fs::path(dir) / "metrics.csv").string();
  std::error_code ec;
  if (!fs::is_regular_file(metrics, ec)) return false;
  std::string text;
  try {
    text = curve_csv(read_metrics_csv(metrics));
  } catch (const std::exception& e) {
    const std::string what = e.what();
    throw std::runtime_error(what.rfind(metrics, 0) == 0 ? what : metrics + ": " + what);
  }
  write_file_atomic((fs::path(dir) / "curve.csv").string(), text);
  return true;
}

SweepResult run_local(const std::vector<SweepRun>& runs, const LocalOptions& o) {
  if (o.jobs < 1) throw std::runtime_error("--jobs: must be >= 1, got " + std::to_string(o.jobs));
  SweepResult res;
  std::deque<std::size_t> queue;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const RunStatus st = run_status(runs[i]);
    if (st.state == RunState::kDone || st.state == RunState::kRunning)
      ++res.skipped;
    else
      queue.push_back(i);
  }
  g_stop.store(0);
  auto old_int = std::signal(SIGINT, sweep_signal);
  auto old_term = std::signal(SIGTERM, sweep_signal);
  std::map<pid_t, Active> active;
  auto log = [&](const std::string& s) {
    if (!o.quiet) std::cout << s << std::endl;
  };
  auto start_eval = [&](std::size_t i) {
    const SweepRun& r = runs[i];
    std::vector<std::string> args = {"eval", r.dir, "--episodes", std::to_string(r.eval_episodes), "--json"};
    if (r.eval_greedy) args.push_back("--greedy");
    const pid_t pid = spawn(o.binary, args, r.dir + "/final-eval.json.tmp", false, r.dir + ".log");
    active[pid] = Active{i, true};
  };
  auto start = [&](std::size_t i) {
    const SweepRun& r = runs[i];
    const RunStatus st = run_status(r);
    fs::create_directories(fs::path(r.dir).parent_path());
    write_file_atomic(r.dir + ".lock", std::to_string(::getpid()) + "\n");
    std::error_code ec;
    fs::remove(r.dir + ".failed", ec);
    if (st.state == RunState::kTrained) {
      log("reproduce: evaluating " + r.key());
      start_eval(i);
      return;
    }
    std::vector<std::string> args;
    if (st.timesteps > 0) {
      args = {"train", "--resume", r.dir, "--steps", std::to_string(r.steps), "--quiet"};
      log("reproduce: resuming " + r.key() + " at " + std::to_string(st.timesteps) + " timesteps");
    } else {
      // No checkpoint: nothing of it is a result yet; start it again.
      fs::remove_all(r.dir, ec);
      args = {"train", "--preset", r.preset, "--algo", r.algo, "--seed", std::to_string(r.seed), "--steps",
              std::to_string(r.steps), "--quiet", "--out", r.dir};
      for (const auto& s : r.sets) {
        args.push_back("--set");
        args.push_back(s);
      }
      log("reproduce: starting " + r.key() + " (" + std::to_string(r.steps) + " timesteps)");
    }
    const pid_t pid = spawn(o.binary, args, r.dir + ".log", true, r.dir + ".log");
    active[pid] = Active{i, false};
  };
  // The run's log names what its seac process failed on; `own` failures are
  // the scheduler's, named by `why`.
  auto fail = [&](std::size_t i, const std::string& why, bool own = false) {
    const SweepRun& r = runs[i];
    std::string line = own ? why : last_line(r.dir + ".log");
    if (line.empty()) line = why;
    write_file_atomic(r.dir + ".failed", line + "\n");
    ++res.failed;
    log("reproduce: FAILED " + r.key() + ": " + line);
  };

  while (!active.empty() || (!queue.empty() && !g_stop.load())) {
    while (!g_stop.load() && !queue.empty() && static_cast<int>(active.size()) < o.jobs) {
      const std::size_t i = queue.front();
      queue.pop_front();
      try {
        start(i);
      } catch (const std::exception& e) {
        fail(i, e.what());
      }
    }
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      break;
    }
    auto it = active.find(pid);
    if (it == active.end()) continue;
    const Active a = it->second;
    active.erase(it);
    const SweepRun& r = runs[a.run];
    const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    std::error_code ec;
    if (!ok) {
      fs::remove(r.dir + "/final-eval.json.tmp", ec);
      if (g_stop.load())
        log("reproduce: stopped " + r.key());
      else
        fail(a.run, a.evaluating ? "seac eval failed" : "seac train failed");
      fs::remove(r.dir + ".lock", ec);
      continue;
    }
    if (!a.evaluating) {
      if (run_status(r).state == RunState::kTrained && !g_stop.load()) {
        try {
          start_eval(a.run);
        } catch (const std::exception& e) {
          fail(a.run, e.what());
          fs::remove(r.dir + ".lock", ec);
        }
        continue;
      }
      log("reproduce: stopped " + r.key() + " (resumable)");
      fs::remove(r.dir + ".lock", ec);
      continue;
    }
    try {
      write_run_curve(r.dir);
    } catch (const std::exception& e) {
      fs::remove(r.dir + "/final-eval.json.tmp", ec);
      fail(a.run, e.what(), true);
      fs::remove(r.dir + ".lock", ec);
      continue;
    }
    fs::rename(r.dir + "/final-eval.json.tmp", r.dir + "/final-eval.json", ec);
    if (ec) {
      fail(a.run, "cannot write " + r.dir + "/final-eval.json: " + ec.message());
    } else {
      ++res.done;
      log("reproduce: done " + r.key() + " (" + run_status(r).detail + ")");
    }
    fs::remove(r.dir + ".lock", ec);
  }
  std::signal(SIGINT, old_int);
  std::signal(SIGTERM, old_term);
  return res;
}

namespace {

std::string exact(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// Runs argv, returns {exit code, stdout}; stderr goes to `err_path`.
std::pair<int, std::string> capture(const std::vector<std::string>& argv, const std::string& err_path) {
  int fds[2];
  if (::pipe(fds) != 0) throw std::runtime_error(std::string("reproduce: pipe failed: ") + std::strerror(errno));
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("reproduce: fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    ::close(fds[0]);
    ::dup2(fds[1], 1);
    const int e = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (e >= 0) ::dup2(e, 2);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execvp(args[0], args.data());
    ::_exit(127);
  }
  ::close(fds[1]);
  std::string out;
  char buf[4096];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) != 0;) {
    if (n < 0) {
      if (errno == EINTR) continue;
      break;
    }
    out.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

}  // namespace

std::string submit_slurm(const Experiment& e, const std::vector<SweepRun>& runs, const std::string& out_dir,
                         const SlurmOptions& o) {
  if (runs.empty()) throw std::runtime_error("reproduce: no runs to submit");
  if (o.cpus < 1) throw std::runtime_error("--slurm-cpus: must be >= 1, got " + std::to_string(o.cpus));
  const fs::path dir = fs::absolute(out_dir);
  const fs::path sdir = dir / "slurm";
  fs::create_directories(sdir);
  write_file_atomic((sdir / "experiment.toml").string(), e.text);
  std::string keys;
  for (const auto& r : runs) keys += r.key() + "\n";
  write_file_atomic((sdir / "runs.txt").string(), keys);
  std::ostringstream sh;
  sh << "#!/bin/bash\n"
     << "# One array task per line of runs.txt: seac reproduce runs that one run (train, then evaluate).\n"
     << "#SBATCH --job-name=seac-reproduce\n"
     << "#SBATCH --array=0-" << runs.size() - 1 << "\n"
     << "#SBATCH --cpus-per-task=" << o.cpus << "\n"
     << "#SBATCH --output=" << (sdir / "task-%a.out").string() << "\n";
  if (!o.partition.empty()) sh << "#SBATCH --partition=" << o.partition << "\n";
  if (!o.time.empty()) sh << "#SBATCH --time=" << o.time << "\n";
  for (const auto& x : o.extra) sh << "#SBATCH " << x << "\n";
  sh << "set -euo pipefail\n"
     << "key=$(sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" " << shell_quote((sdir / "runs.txt").string()) << ")\n"
     << "exec " << shell_quote(o.binary) << " reproduce --file " << shell_quote((sdir / "experiment.toml").string())
     << " --out " << shell_quote(dir.string()) << " --budget-scale " << exact(o.budget_scale)
     << " --only \"$key\" --jobs 1\n";
  const std::string script = (sdir / "job.sh").string();
  write_file_atomic(script, sh.str());
  fs::permissions(script, fs::perms::owner_all | fs::perms::group_read | fs::perms::others_read);
  const std::string err = (sdir / "sbatch.err").string();
  std::pair<int, std::string> res;
  try {
    res = capture({"sbatch", "--parsable", script}, err);
  } catch (const std::exception& ex) {
    throw std::runtime_error(std::string("reproduce: Slurm is not reachable: ") + ex.what());
  }
  if (res.first == 127)
    throw std::runtime_error("reproduce: Slurm is not reachable: sbatch not found (install slurm-client, or use "
                             "the local backend)");
  if (res.first != 0) {
    const std::string why = last_line(err);
    throw std::runtime_error("reproduce: sbatch refused the job (exit " + std::to_string(res.first) +
                             "): " + (why.empty() ? "no message" : why));
  }
  std::string id = res.second.substr(0, res.second.find_first_of(";\n"));
  if (id.empty()) throw std::runtime_error("reproduce: sbatch printed no job id");
  write_file_atomic((sdir / "job.json").string(),
                    json{{"job_id", id}, {"runs", runs.size()}, {"script", script}}.dump(2) + "\n");
  return id;
}

std::string status_table(const std::vector<SweepRun>& runs) {
  std::ostringstream out;
  std::map<std::string, int> counts;
  char buf[512];
  std::snprintf(buf, sizeof buf, "%-28s %-6s %5s  %-11s %16s  %s\n", "task", "algo", "seed", "state", "timesteps",
                "detail");
  out << buf;
  for (const auto& r : runs) {
    const RunStatus st = run_status(r);
    ++counts[run_state_name(st.state)];
    const std::string ts = std::to_string(st.timesteps) + "/" + std::to_string(r.steps);
    std::snprintf(buf, sizeof buf, "%-28s %-6s %5lld  %-11s %16s  %s\n", r.task.c_str(), r.algo.c_str(),
                  static_cast<long long>(r.seed), run_state_name(st.state), ts.c_str(), st.detail.c_str());
    out << buf;
  }
  out << runs.size() << " runs:";
  for (const auto& [k, v] : counts) out << " " << v << " " << k;
  out << "\n";
  return out.str();
}

}  // namespace seac::train
