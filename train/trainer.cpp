#include "train/trainer.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include "sim/json_int.h"
#include "sim/registry.h"
#include "sim/vector_env.h"
#include "train/evaluate.h"
#include "train/metrics.h"
#include "train/run_dir.h"
#include "train/tensorboard.h"
#include "train/threads.h"

namespace seac::train {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr const char* kCheckpointFormat = "seac-checkpoint-2";

std::atomic<int> g_signal{0};
// Records the signal; a second one gets the default action (stops at once).
extern "C" void record_signal(int s) {
  g_signal.store(s);
  std::signal(s, SIG_DFL);
}

// Installs SIGINT/SIGTERM handlers for the lifetime of the guard.
class SignalGuard {
 public:
  explicit SignalGuard(bool on) : on_(on) {
    if (!on_) return;
    g_signal.store(0);
    old_int_ = std::signal(SIGINT, record_signal);
    old_term_ = std::signal(SIGTERM, record_signal);
  }
  ~SignalGuard() {
    if (!on_) return;
    std::signal(SIGINT, old_int_);
    std::signal(SIGTERM, old_term_);
  }
  SignalGuard(const SignalGuard&) = delete;
  SignalGuard& operator=(const SignalGuard&) = delete;

 private:
  bool on_;
  void (*old_int_)(int) = SIG_DFL;
  void (*old_term_)(int) = SIG_DFL;
};

bool crossed(std::int64_t prev, std::int64_t cur, std::int64_t interval) {
  return interval > 0 && cur / interval > prev / interval;
}

std::string format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const auto t = static_cast<long long>(s + 0.5);
  char buf[64];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%lldh%02lldm", t / 3600, (t / 60) % 60);
  else if (t >= 60)
    std::snprintf(buf, sizeof buf, "%lldm%02llds", t / 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%llds", t);
  return buf;
}

std::string checkpoint_name(std::int64_t timesteps) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "step-%012lld", static_cast<long long>(timesteps));
  return buf;
}

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

// The config JSON without the keys a resume may change.
json comparable(json j) {
  j.erase("steps");
  j.erase("num_updates");
  return j;
}

struct Built {
  sim::EnvSpec spec;
  std::unique_ptr<sim::VectorEnv> venv;
  std::unique_ptr<agents::Learner> learner;
};

Built build(const TrainConfig& cfg) {
  use_single_thread();
  Built b;
  b.spec = sim::parse_env_id(cfg.env_id, cfg.env_args);
  std::vector<std::unique_ptr<sim::Env>> envs;
  for (int i = 0; i < cfg.hp.num_processes; ++i) envs.push_back(sim::make_env(b.spec));
  const sim::Env& e0 = *envs[0];
  const agents::LearnerShape shape = learner_shape_for(e0, cfg.hp.num_processes, cfg.env_id);
  b.venv = std::make_unique<sim::VectorEnv>(std::move(envs), cfg.time_limit);
  b.learner = agents::Learner::create(cfg.hp, shape, cfg.seed);
  return b;
}

// action_dim only for continuous learners, so that discrete checkpoints
// written before continuous control existed keep their shape.
json shape_json(const agents::LearnerShape& s) {
  json j{{"num_agents", s.num_agents}, {"obs_size", s.obs_size}, {"num_actions", s.num_actions},
         {"num_envs", s.num_envs}};
  if (s.action_dim > 0) j["action_dim"] = s.action_dim;
  if (s.action_masks) j["action_masks"] = true;  // only then, so that other checkpoints keep their shape
  return j;
}

// An integer field of trainer.json (get<T>() of an out-of-range float is
// undefined behaviour; see sim/json_int.h).
template <typename T>
T int_at(const json& j, const char* key, const std::string& ckpt) {
  const json& v = j.at(key);
  const std::optional<T> x = sim::json_integer<T>(v);
  if (!x) throw std::runtime_error(ckpt + "/trainer.json: " + key + " must be an integer in range, got " + v.dump());
  return *x;
}

// One training session (fresh or resumed) over a built environment/learner.
class Session {
 public:
  // After the first 100 episode ends: if every one was a truncation and the
  // learner bootstraps truncations upstream's way, say once on stderr that no
  // episode's last value is anchored (train/README.md, "Episodes that only
  // end by a time limit").
  void count_truncations(const sim::VectorEnv& venv) {
    for (int e = 0; e < venv.num_envs(); ++e) {
      ends_seen_ += venv.ended()[e];
      truncations_seen_ += venv.truncated()[e];
    }
    if (ends_seen_ < 100) return;
    truncation_checked_ = true;
    if (truncations_seen_ == ends_seen_ && cfg_.hp.use_proper_time_limits)
      std::cerr << "seac train: note: the first " << ends_seen_
                << " episodes all ended by the time limit; with use_proper_time_limits=true the return of a "
                   "truncated step is its own value prediction, so no value is anchored by an episode end and the "
                   "critic can diverge (see train/README.md); --set use_proper_time_limits=false treats the limit "
                   "as the end\n";
  }

  Session(TrainConfig cfg, TrainOptions opt, Built built)
      : cfg_(std::move(cfg)), opt_(std::move(opt)), b_(std::move(built)), window_(b_.venv->num_agents()) {}

  void start_fresh() {
    b_.venv->reset(cfg_.seed);
    b_.learner->start(b_.venv->obs(), b_.venv->action_mask());
    if (!opt_.out_dir.empty()) {
      fs::create_directories(opt_.out_dir);
      write_file_atomic(path("config.json"), cfg_.to_json().dump(2) + "\n");
      fs::create_directories(path("tb"));
      event_file_ = "tb/" + event_file_name();
      tb_ = std::make_unique<EventWriter>(path(event_file_));
      csv_.open(path("metrics.csv"), std::ios::trunc);
      if (!csv_) throw std::runtime_error("cannot write " + path("metrics.csv"));
      csv_ << join(metrics_columns(b_.venv->num_agents()), ",") << "\n";
      csv_.flush();
      fs::create_directories(path("checkpoints"));
    }
  }

  // Loads a checkpoint's state; touches no file. Then `reopen_files` cuts the
  // run's outputs back to the checkpoint.
  void load(const std::string& ckpt_dir, const json& t) {
    try {
      const json want_shape = shape_json(b_.learner->shape());
      if (t.at("shape") != want_shape)
        throw std::runtime_error("checkpoint " + ckpt_dir + " has shape " + t.at("shape").dump() +
                                 ", the run's environment gives " + want_shape.dump());
      const std::string learner_path = (fs::path(ckpt_dir) / "learner.bin").string();
      b_.learner->from_bytes(read_text_file(learner_path), learner_path);
      b_.venv->load(t.at("venv"));  // the learner's file holds its rollout position and observations
      updates_ = int_at<std::int64_t>(t, "updates", ckpt_dir);
      metrics_rows_ = int_at<std::int64_t>(t, "metrics_rows", ckpt_dir);
      window_.from_json(t.at("window"));
      if (!t.at("best_eval").is_null()) best_eval_ = t.at("best_eval").get<double>();
      event_file_ = t.at("event_file").get<std::string>();
      event_bytes_ = int_at<std::int64_t>(t, "event_bytes", ckpt_dir);
      latest_dir_ = fs::path(ckpt_dir).filename().string();
    } catch (const json::exception& e) {
      throw std::runtime_error("checkpoint " + ckpt_dir + "/trainer.json: " + e.what());
    }
  }

  void reopen_files(bool config_changed) {
    const std::string csv_path = path("metrics.csv");
    const auto table_text = read_text_file(csv_path);
    std::istringstream in(table_text);
    std::string line, kept;
    const std::string header = join(metrics_columns(b_.venv->num_agents()), ",");
    std::int64_t n = -1;
    while (n < metrics_rows_ && std::getline(in, line)) {
      if (n == -1 && line != header) throw std::runtime_error(csv_path + ": header differs from this run's columns");
      kept += line + "\n";
      ++n;
    }
    if (n < metrics_rows_)
      throw std::runtime_error(csv_path + " has " + std::to_string(n < 0 ? 0 : n) + " rows, the checkpoint expects " +
                               std::to_string(metrics_rows_));
    // Everything is checked; now the files change.
    if (config_changed) write_file_atomic(path("config.json"), cfg_.to_json().dump(2) + "\n");
    write_file_atomic(csv_path, kept);
    csv_.open(csv_path, std::ios::app);
    if (!csv_) throw std::runtime_error("cannot append to " + csv_path);
    std::error_code ec;
    if (fs::exists(path(event_file_), ec)) {
      tb_ = std::make_unique<EventWriter>(path(event_file_), event_bytes_);
    } else {
      fs::create_directories(path("tb"));
      event_file_ = "tb/" + event_file_name();
      tb_ = std::make_unique<EventWriter>(path(event_file_));
      if (opt_.log) *opt_.log << "seac: TensorBoard file of the checkpoint is missing; writing " << event_file_ << "\n";
    }
  }

  void check_resume_feasible() const {
    if (updates_ > cfg_.num_updates())
      throw std::runtime_error("steps: the checkpoint is at " + std::to_string(updates_ * cfg_.steps_per_update()) +
                               " timesteps, beyond the budget of " + std::to_string(cfg_.steps));
  }

  TrainSummary run() {
    SignalGuard guard(opt_.handle_signals);
    const auto t0 = Clock::now();
    auto last_row_time = t0;
    const std::int64_t spu = cfg_.steps_per_update();
    const std::int64_t total = cfg_.num_updates();
    const std::int64_t first_update = updates_;
    std::int64_t last_row_ts = updates_ * spu;
    sim::VectorEnv& venv = *b_.venv;
    agents::Learner& learner = *b_.learner;
    sim::ActionBuffer actions(venv.action_space(), static_cast<std::size_t>(venv.num_envs()) * venv.num_agents());
    const bool box = actions.is_float();
    TrainSummary sum;

    while (updates_ < total) {
      for (int t = 0; t < cfg_.hp.num_steps; ++t) {
        if (box)
          learner.act(actions.floats());
        else
          learner.act(actions.ints());
        venv.step(actions);
        learner.observe(venv.obs(), venv.rewards(), venv.ended(), venv.truncated(), venv.final_obs(),
                        venv.action_mask(), venv.final_action_mask());
        for (const auto& ep : venv.finished()) window_.add_episode(ep);
        if (!truncation_checked_) count_truncations(venv);
      }
      const std::int64_t prev_ts = updates_ * spu;
      const std::int64_t ts = prev_ts + spu;
      agents::UpdateStats stats;
      try {
        stats = learner.update();
      } catch (const std::exception& e) {
        // The learner refuses non-finite losses itself; name the step and the checkpoint.
        const std::string what = e.what();
        if (what.find("non-finite") == std::string::npos) throw;
        fail_non_finite(what, ts);
      }
      ++updates_;
      check_finite(stats, ts);
      window_.add_update(stats);

      const bool last = updates_ == total;
      const bool stop = g_signal.load() != 0 && opt_.handle_signals;
      std::optional<EvalResult> eval;
      bool new_best = false;
      if (cfg_.eval_episodes > 0 && cfg_.eval_interval > 0 && (crossed(prev_ts, ts, cfg_.eval_interval) || last)) {
        eval = evaluate_policy(learner, b_.spec, cfg_.time_limit, cfg_.eval_episodes, false,
                               cfg_.seed + 1'000'000'000ULL + static_cast<std::uint64_t>(ts));
        if (!best_eval_ || eval->mean > *best_eval_) {
          best_eval_ = eval->mean;
          new_best = true;
        }
      }
      if (crossed(prev_ts, ts, cfg_.log_interval) || last || eval) {
        const auto now = Clock::now();
        const double dt = std::chrono::duration<double>(now - last_row_time).count();
        MetricsRow row;
        row.timesteps = ts;
        row.updates = updates_;
        if (eval) {
          row.eval_mean = eval->mean;
          row.eval_std = eval->std;
        }
        row.timesteps_per_second = dt > 0 ? static_cast<double>(ts - last_row_ts) / dt : 0.0;
        if (window_.episodes > 0) sum.last_return_mean = window_.return_sum / static_cast<double>(window_.episodes);
        write_row(row);
        progress(row, std::chrono::duration<double>(now - t0).count(), ts - first_update * spu, eval);
        window_.clear();
        last_row_time = now;
        last_row_ts = ts;
      }
      if (opt_.video_hook && crossed(prev_ts, ts, opt_.video_every))
        opt_.video_hook(VideoRequest{learner, cfg_, ts, opt_.out_dir});
      if (!opt_.out_dir.empty() && (crossed(prev_ts, ts, cfg_.save_interval) || last || new_best || stop))
        save_checkpoint(ts, new_best);
      if (opt_.on_update) opt_.on_update(ts);
      if (stop) {
        sum.interrupted = true;
        break;
      }
    }
    const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
    sum.timesteps = updates_ * spu;
    sum.updates = updates_;
    sum.session_timesteps = (updates_ - first_update) * spu;
    sum.seconds = secs;
    sum.timesteps_per_second = secs > 0 ? static_cast<double>(sum.session_timesteps) / secs : 0.0;
    if (best_eval_) sum.best_eval = *best_eval_;
    sum.checkpoints = checkpoints_;
    sum.checkpoint_seconds = checkpoint_seconds_;
    sum.checkpoint_seconds_max = checkpoint_seconds_max_;
    if (!latest_dir_.empty()) sum.last_checkpoint = (fs::path(opt_.out_dir) / "checkpoints" / latest_dir_).string();
    return sum;
  }

 private:
  std::string path(const std::string& rel) const { return (fs::path(opt_.out_dir) / rel).string(); }

  [[noreturn]] void fail_non_finite(const std::string& what, std::int64_t ts) {
    if (csv_.is_open()) csv_.flush();
    if (tb_) tb_->flush();
    std::ostringstream m;
    m << what << " in update " << updates_ + 1 << " (timestep " << ts << "); run stopped, ";
    if (latest_dir_.empty())
      m << "no checkpoint was written yet";
    else
      m << "last good checkpoint " << path("checkpoints/" + latest_dir_);
    throw NonFiniteLoss(m.str());
  }

  void check_finite(const agents::UpdateStats& s, std::int64_t ts) {
    const std::vector<std::pair<const char*, const std::vector<float>*>> per_agent = {
        {"policy_loss", &s.policy_loss},           {"value_loss", &s.value_loss},
        {"entropy", &s.entropy},                   {"seac_policy_loss", &s.seac_policy_loss},
        {"seac_value_loss", &s.seac_value_loss},   {"grad_norm", &s.grad_norm}};
    for (const auto& [name, v] : per_agent)
      for (std::size_t a = 0; a < v->size(); ++a)
        if (!std::isfinite((*v)[a])) {
          --updates_;
          std::ostringstream m;
          m << "non-finite loss: agent " << a << " " << name << " = " << (*v)[a];
          fail_non_finite(m.str(), ts);
        }
  }

  void write_row(const MetricsRow& row) {
    if (opt_.out_dir.empty()) return;
    const auto values = metrics_values(window_, row);
    csv_ << format_csv_row(values) << "\n";
    csv_.flush();
    if (!csv_) throw std::runtime_error("write to " + path("metrics.csv") + " failed: " + std::strerror(errno));
    ++metrics_rows_;
    std::vector<std::pair<std::string, float>> scalars;
    for (const auto& [name, v] : values)
      if (v && name != "timesteps") scalars.emplace_back(name, static_cast<float>(*v));
    tb_->add_scalars(scalars, row.timesteps);
    tb_->flush();
  }

  void progress(const MetricsRow& row, double elapsed, std::int64_t session_ts, const std::optional<EvalResult>& ev) {
    if (!opt_.log) return;
    const double rate = elapsed > 0 ? static_cast<double>(session_ts) / elapsed : 0.0;
    const double left = rate > 0 ? static_cast<double>(cfg_.num_updates() * cfg_.steps_per_update() - row.timesteps) / rate
                                 : std::nan("");
    char buf[512];
    std::string ret = "-";
    if (window_.episodes > 0) {
      std::snprintf(buf, sizeof buf, "%.4g (%lld ep)", window_.return_sum / static_cast<double>(window_.episodes),
                    static_cast<long long>(window_.episodes));
      ret = buf;
    }
    std::string evs;
    if (ev) {
      std::snprintf(buf, sizeof buf, "  eval %.4g +- %.3g", ev->mean, ev->std);
      evs = buf;
    }
    std::snprintf(buf, sizeof buf, "timesteps %lld/%lld (%.1f%%)  %.0f steps/s  return %s%s  left %s",
                  static_cast<long long>(row.timesteps),
                  static_cast<long long>(cfg_.num_updates() * cfg_.steps_per_update()),
                  100.0 * static_cast<double>(row.updates) / static_cast<double>(cfg_.num_updates()), rate,
                  ret.c_str(), evs.c_str(), format_duration(left).c_str());
    *opt_.log << buf << std::endl;
  }

  void save_checkpoint(std::int64_t ts, bool best) {
    const auto t0 = Clock::now();
    csv_.flush();
    tb_->flush();
    const fs::path root = path("checkpoints");
    const std::string name = checkpoint_name(ts);
    const fs::path tmp = root / (".tmp-" + name);
    const fs::path dir = root / name;
    fs::remove_all(tmp);
    fs::create_directories(tmp);
    try {
      const std::string learner_bytes = b_.learner->to_bytes();
      write_file_atomic((tmp / "learner.bin").string(), learner_bytes);
      json t;
      t["format"] = kCheckpointFormat;
      t["config"] = cfg_.to_json();
      t["timesteps"] = ts;
      t["updates"] = updates_;
      t["metrics_rows"] = metrics_rows_;
      t["event_file"] = event_file_;
      t["event_bytes"] = tb_->bytes();
      t["window"] = window_.to_json();
      t["best_eval"] = best_eval_ ? json(*best_eval_) : json(nullptr);
      t["shape"] = shape_json(b_.learner->shape());
      t["venv"] = b_.venv->save();
      const std::string trainer_text = t.dump() + "\n";
      write_file_atomic((tmp / "trainer.json").string(), trainer_text);
      // Last: the manifest makes the directory a checkpoint.
      write_file_atomic((tmp / "manifest.json").string(),
                        manifest_json({{"learner.bin", learner_bytes}, {"trainer.json", trainer_text}}));
    } catch (...) {
      // A failed write (a full disk) leaves no partial checkpoint behind; the
      // previous one and its pointer are untouched.
      std::error_code ec;
      fs::remove_all(tmp, ec);
      throw;
    }
    fs::remove_all(dir);
    fs::rename(tmp, dir);
    sync_dir(root.string());
    write_file_atomic((root / "latest.json").string(),
                      json{{"dir", name}, {"timesteps", ts}}.dump() + "\n");
    latest_dir_ = name;
    if (best) {
      write_file_atomic((root / "best.json").string(),
                        json{{"dir", name}, {"timesteps", ts}, {"eval_return", *best_eval_}}.dump() + "\n");
      best_dir_ = name;
    }
    if (best_dir_.empty()) {
      std::error_code ec;
      if (fs::exists(root / "best.json", ec)) best_dir_ = read_json_file((root / "best.json").string()).value("dir", "");
    }
    // Drop checkpoints neither pointer names (and stale temporaries).
    for (const auto& entry : fs::directory_iterator(root)) {
      if (!entry.is_directory()) continue;
      const std::string n = entry.path().filename().string();
      if (n != latest_dir_ && n != best_dir_) fs::remove_all(entry.path());
    }
    const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
    ++checkpoints_;
    checkpoint_seconds_ += secs;
    checkpoint_seconds_max_ = std::max(checkpoint_seconds_max_, secs);
  }

  TrainConfig cfg_;
  TrainOptions opt_;
  Built b_;
  std::int64_t ends_seen_ = 0, truncations_seen_ = 0;
  bool truncation_checked_ = false;
  MetricsWindow window_;
  std::int64_t updates_ = 0;
  std::int64_t metrics_rows_ = 0;
  std::optional<double> best_eval_;
  std::string latest_dir_, best_dir_;
  std::string event_file_;
  std::int64_t event_bytes_ = 0;
  std::int64_t checkpoints_ = 0;
  double checkpoint_seconds_ = 0, checkpoint_seconds_max_ = 0;
  std::unique_ptr<EventWriter> tb_;
  std::ofstream csv_;
};

json read_checkpoint_json(const std::string& ckpt) {
  verify_manifest(ckpt, {"learner.bin", "trainer.json"});
  const json t = read_json_file((fs::path(ckpt) / "trainer.json").string());
  if (!t.is_object() || t.value("format", "") != kCheckpointFormat)
    throw std::runtime_error(ckpt + "/trainer.json: not a " + std::string(kCheckpointFormat) + " file");
  return t;
}

// Checks that a checkpoint's trainer.json holds one environment per copy of
// the config before the (costly) environments are built for it.
void check_env_count(const json& t, const TrainConfig& cfg, const std::string& ckpt) {
  const auto n = static_cast<std::size_t>(cfg.hp.num_processes);
  const bool ok = t.contains("venv") && t["venv"].is_object() && t["venv"].contains("envs") &&
                  t["venv"]["envs"].is_array() && t["venv"]["envs"].size() == n;
  if (!ok)
    throw std::runtime_error(ckpt + "/trainer.json: \"venv\" must hold the states of " + std::to_string(n) +
                             " environment copies (num_processes)");
}

}  // namespace

TrainSummary train(const TrainConfig& config, const TrainOptions& options) {
  config.validate();
  if (!options.out_dir.empty() && dir_nonempty(options.out_dir))
    throw std::runtime_error("--out " + options.out_dir +
                             " exists and is not empty; refusing to overwrite it (continue it with --resume " +
                             options.out_dir + ", or choose another --out)");
  Built b = build(config);
  Session s(config, options, std::move(b));
  s.start_fresh();
  return s.run();
}

TrainSummary resume(const std::string& run_dir, std::optional<std::int64_t> steps, TrainOptions options) {
  const std::string config_path = (fs::path(run_dir) / "config.json").string();
  std::error_code ec;
  if (!fs::is_regular_file(config_path, ec))
    throw std::runtime_error("--resume " + run_dir + ": not a run directory (no config.json)");
  TrainConfig cfg = TrainConfig::from_json(read_json_file(config_path));
  const bool changed = steps && *steps != cfg.steps;
  if (steps) {
    cfg.steps = *steps;
    cfg.validate();
  }
  const std::string ckpt = resolve_checkpoint(run_dir);
  const json t = read_checkpoint_json(ckpt);
  // Both sides through TrainConfig, so that keys added since the checkpoint
  // was written (with their defaults) do not count as a difference.
  json stored;
  try {
    if (t.contains("config")) stored = TrainConfig::from_json(t["config"]).to_json();
  } catch (const std::exception& e) {
    throw std::runtime_error("checkpoint " + ckpt + "/trainer.json: config: " + e.what());
  }
  if (stored.is_null() || comparable(stored) != comparable(cfg.to_json()))
    throw std::runtime_error("checkpoint " + ckpt + " was written for another configuration than " + config_path);
  options.out_dir = run_dir;
  check_env_count(t, cfg, ckpt);
  Built b = build(cfg);
  Session s(cfg, options, std::move(b));
  s.load(ckpt, t);
  s.check_resume_feasible();
  s.reopen_files(changed);
  return s.run();
}

void check_checkpoint(const std::string& ckpt_dir) {
  const json t = read_checkpoint_json(ckpt_dir);
  TrainConfig cfg;
  try {
    cfg = TrainConfig::from_json(t.at("config"));
  } catch (const json::exception& e) {
    throw std::runtime_error(ckpt_dir + "/trainer.json: " + e.what());
  }
  cfg.validate();
  check_env_count(t, cfg, ckpt_dir);
  Session s(cfg, TrainOptions{}, build(cfg));
  s.load(ckpt_dir, t);
}

LoadedPolicy load_policy(const std::string& path, bool best) {
  use_single_thread();
  LoadedPolicy p;
  p.checkpoint = resolve_checkpoint(path, best);
  const json t = read_checkpoint_json(p.checkpoint);
  try {
    p.config = TrainConfig::from_json(t.at("config"));
    p.timesteps = int_at<std::int64_t>(t, "timesteps", p.checkpoint);
    const json& sh = t.at("shape");
    agents::LearnerShape shape;
    shape.num_agents = int_at<int>(sh, "num_agents", p.checkpoint);
    shape.obs_size = int_at<int>(sh, "obs_size", p.checkpoint);
    shape.num_actions = int_at<int>(sh, "num_actions", p.checkpoint);
    shape.num_envs = int_at<int>(sh, "num_envs", p.checkpoint);
    if (sh.contains("action_dim")) shape.action_dim = int_at<int>(sh, "action_dim", p.checkpoint);
    if (sh.contains("action_masks")) shape.action_masks = sh.at("action_masks").get<bool>();
    p.learner = agents::Learner::create(p.config.hp, shape, p.config.seed);
  } catch (const json::exception& e) {
    throw std::runtime_error(p.checkpoint + "/trainer.json: " + e.what());
  }
  p.learner->load((fs::path(p.checkpoint) / "learner.bin").string());
  return p;
}

}  // namespace seac::train
