// seac render: episodes of an environment to an H.264 MP4 (and PNG frames),
// acting randomly or with a trained checkpoint; seac bench render: frames
// per second of rendering plus encoding.
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <system_error>
#include <string>
#include <vector>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "render/record.h"
#include "sim/registry.h"
#include "train/commands.h"
#include "train/evaluate.h"
#include "train/policy_env.h"
#include "train/trainer.h"

namespace seac::cli {
namespace {

struct FrameCli {
  int width = 640;
  int height = 480;
  std::string camera;
  bool shadows = false;
  int samples = 0;
  bool native = false;
};

void add_frame_options(CLI::App& sub, FrameCli& f) {
  sub.add_option("--width", f.width, "frame width in pixels (even for video)")->capture_default_str();
  sub.add_option("--height", f.height, "frame height in pixels (even for video)")->capture_default_str();
  sub.add_option("--camera", f.camera,
                 "MuJoCo worlds: a camera of the model (default: 'perspective', else 'top') or 'free'; "
                 "grid and MPE worlds: 'top'; SMAClite: 'top' (the playable area) or 'map' (the whole map)");
  sub.add_flag("--shadows", f.shadows, "MuJoCo worlds: draw shadows and reflections (slower)");
  sub.add_option("--samples", f.samples, "MuJoCo worlds: multisampling 0, 2, 4 or 8")->capture_default_str();
  sub.add_flag("--native-size", f.native,
               "grid, MPE and SMAClite worlds: upstream's window size (30-pixel warehouse / 50-pixel foraging "
               "cells, 700x700 MPE, 32 pixels per SMAClite map unit) instead of --width/--height");
}

render::RenderOptions to_render_options(const FrameCli& f, const sim::Env& env) {
  render::RenderOptions r;
  r.width = f.width;
  r.height = f.height;
  if (f.native && !render::native_frame_size(env, r.width, r.height))
    throw std::runtime_error("--native-size: " + env.family() + " has no upstream window size; use --width/--height");
  r.camera = f.camera;
  r.shadows = f.shadows;
  r.reflections = f.shadows;
  r.samples = f.samples;
  return r;
}

// llvmpipe draws with one worker thread per core unless told otherwise; the
// benchmark measures one core: LP_NUM_THREADS=0 rasterises in the calling
// thread (an LP_NUM_THREADS already set is kept).
void single_thread_gl() { ::setenv("LP_NUM_THREADS", "0", 0); }

struct RenderCli {
  std::string env;
  std::vector<std::string> env_args;
  std::string checkpoint;
  bool best = false;
  bool greedy = false;
  int episodes = 1;
  std::uint64_t seed = 0;
  int max_steps = -1;
  std::string out;
  std::string frames;
  int fps = 30;
  int crf = 23;
  std::string preset = "ultrafast";
  FrameCli frame;
};

void run_render(const RenderCli& o) {
  if (o.out.empty() && o.frames.empty()) throw std::runtime_error("render: give --out FILE.mp4 and/or --frames DIR");
  if (!o.out.empty() && std::filesystem::path(o.out).extension() != ".mp4")
    throw std::runtime_error("render: --out '" + o.out + "' must end in .mp4");
  if (o.episodes < 1) throw std::runtime_error("render: --episodes must be >= 1, got " + std::to_string(o.episodes));

  PolicyEnv pe = make_policy_env("render", o.checkpoint, o.best, o.greedy, o.env, o.env_args, o.max_steps);
  sim::Env* env = pe.env.get();
  const std::string& id = pe.env_id;
  const int max_steps = pe.max_steps;
  const render::PolicyFn policy = pe.policy ? pe.policy : render::random_policy(o.seed ^ 0x7265636fULL);

  render::RecordOptions ro;
  ro.render = to_render_options(o.frame, *env);
  ro.fps = o.fps;
  ro.crf = o.crf;
  ro.preset = o.preset;
  ro.episodes = o.episodes;
  ro.max_steps = max_steps;
  ro.seed = o.seed;
  ro.frames_dir = o.frames;
  const auto t0 = std::chrono::steady_clock::now();
  const render::RecordResult r = render::record_episodes(*env, policy, o.out, ro);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::ostringstream line;
  line << std::fixed << std::setprecision(3);
  line << id << ": " << r.lengths.size() << " episode(s), " << r.frames << " frames " << ro.render.width << "x"
       << ro.render.height;
  if (!o.out.empty()) line << " -> " << o.out << " (" << o.fps << " fps)";
  if (!o.frames.empty()) line << " + PNGs in " << o.frames;
  line << "; " << (pe.loaded ? "policy " + pe.loaded->checkpoint : std::string("random actions")) << "; returns";
  for (const auto& ep : r.returns) {
    float total = 0;
    for (float x : ep) total += x;
    line << " " << total;
  }
  line << std::setprecision(1) << "; " << r.frames / secs << " frames/s";
  std::cout << line.str() << "\n";
}

struct BenchRenderCli {
  std::string env;
  std::vector<std::string> env_args;
  int frames = 300;
  std::uint64_t seed = 0;
  bool json = false;
  std::string preset = "ultrafast";
  int crf = 23;
  bool no_encode = false;
  FrameCli frame;
};

void run_bench_render(const BenchRenderCli& o) {
  if (o.frames < 1 || o.frames > 1000000)
    throw std::runtime_error("bench render: --frames must be in [1, 1000000], got " + std::to_string(o.frames));
  single_thread_gl();
  std::unique_ptr<sim::Env> env = sim::make_env(o.env, o.env_args);
  const render::RenderOptions ro = to_render_options(o.frame, *env);
  render::EnvRenderer renderer(*env, ro);
  std::unique_ptr<render::VideoWriter> video;
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("seac_bench_render_" + std::to_string(::getpid()) + ".mp4")).string();
  if (!o.no_encode) {
    render::VideoOptions vo;
    vo.width = ro.width;
    vo.height = ro.height;
    vo.preset = o.preset;
    vo.crf = o.crf;
    video = std::make_unique<render::VideoWriter>(path, vo);
  }
  auto policy = render::random_policy(o.seed);
  sim::ActionBuffer actions(env->action_space(), static_cast<std::size_t>(env->num_agents()));
  env->reset(o.seed);
  render::Image frame;
  using clock = std::chrono::steady_clock;
  double t_sim = 0, t_render = 0, t_encode = 0;
  const auto start = clock::now();
  const std::clock_t cpu_start = std::clock();
  for (int k = 0; k < o.frames; ++k) {
    const auto a = clock::now();
    if (k > 0) {
      policy(*env, actions);
      env->step(actions);
      if (env->done() || env->truncated()) env->reset();
    }
    const auto b = clock::now();
    renderer.render(*env, frame);
    const auto c = clock::now();
    if (video) video->write(frame);
    const auto d = clock::now();
    t_sim += std::chrono::duration<double>(b - a).count();
    t_render += std::chrono::duration<double>(c - b).count();
    t_encode += std::chrono::duration<double>(d - c).count();
  }
  if (video) {
    const auto c = clock::now();
    video->finish();
    t_encode += std::chrono::duration<double>(clock::now() - c).count();
  }
  const double total = std::chrono::duration<double>(clock::now() - start).count();
  // Process CPU time (all threads): the figure for "one core" on a shared machine.
  const double cpu = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  std::uintmax_t bytes = 0;
  if (video) {
    bytes = std::filesystem::file_size(path);
    std::filesystem::remove(path);
  }
  const double fps = o.frames / total;
  const double render_fps = o.frames / t_render;
  const double encode_fps = video ? o.frames / t_encode : 0.0;
  if (o.json) {
    nlohmann::json j{{"env", o.env},          {"frames", o.frames},          {"width", ro.width},
                     {"height", ro.height},   {"seconds", total},            {"frames_per_second", fps},
                     {"render_frames_per_second", render_fps}, {"encode_frames_per_second", encode_fps},
                     {"sim_seconds", t_sim},  {"cpu_seconds", cpu}, {"cpu_frames_per_second", o.frames / cpu},  {"encoded", !o.no_encode},     {"preset", o.preset},
                     {"video_bytes", bytes},  {"gl_threads", std::getenv("LP_NUM_THREADS")},
                     {"mujoco", renderer.mujoco() != nullptr}};
    std::cout << j.dump() << "\n";
  } else {
    std::cout << std::fixed << std::setprecision(1) << o.env << ": " << fps << " frames/s "
              << (o.no_encode ? "rendering" : "rendering + H.264 encoding") << " at " << ro.width << "x" << ro.height
              << " (" << o.frames << " frames, " << std::setprecision(2) << total << " s wall, " << cpu
              << " s CPU = " << std::setprecision(1) << o.frames / cpu << " frames per CPU-second; render alone "
              << render_fps << " frames/s";
    if (video) std::cout << ", encode alone " << encode_fps << " frames/s, preset " << o.preset;
    std::cout << "; 1 thread, LP_NUM_THREADS=" << std::getenv("LP_NUM_THREADS") << ")\n";
  }
}

}  // namespace

void record_training_video(const train::VideoRequest& r) {
  if (r.run_dir.empty()) return;
  const std::filesystem::path dir = std::filesystem::path(r.run_dir) / "videos";
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("video: cannot create '" + dir.string() + "': " + ec.message());
  std::unique_ptr<sim::Env> env = sim::make_env(r.config.env_id, r.config.env_args);
  agents::Learner* learner = &r.learner;
  const render::PolicyFn policy = [learner](const sim::Env& e, sim::ActionBuffer& actions) {
    train::act_eval(*learner, e.obs_all(), 1, actions, /*greedy=*/true, e.action_mask());
  };
  render::RecordOptions ro;
  ro.max_steps = r.config.time_limit;
  // The same start state in every video of a run, so they compare.
  ro.seed = r.config.seed + 50000;
  render::record_episode(*env, policy, (dir / ("step-" + std::to_string(r.timesteps) + ".mp4")).string(), ro);
}

void add_render_command(CLI::App& app) {
  auto o = std::make_shared<RenderCli>();
  CLI::App* sub = app.add_subcommand(
      "render", "Record episodes to an H.264 MP4 (--out) and/or PNG frames (--frames), with random actions or a "
                "trained checkpoint");
  sub->add_option("--env", o->env, "environment id (default with --checkpoint: the run's)");
  sub->add_option("--env-arg", o->env_args, "environment parameter override key=value (repeatable)");
  sub->add_option("--checkpoint", o->checkpoint, "RUN_DIR (latest checkpoint) or a checkpoint directory");
  sub->add_flag("--best", o->best, "with --checkpoint RUN_DIR: the run's best checkpoint");
  sub->add_flag("--greedy", o->greedy, "with --checkpoint: act with each policy's mode (default: sample)");
  sub->add_option("--episodes", o->episodes, "episodes to record")->capture_default_str();
  sub->add_option("--seed", o->seed, "seed of the first reset and of the random actions")->capture_default_str();
  sub->add_option("--max-steps", o->max_steps,
                  "steps per episode at most (default: the run's time limit, else the environment's own end)");
  sub->add_option("--out", o->out, "output video FILE.mp4");
  sub->add_option("--frames", o->frames, "also write every frame as DIR/frame_NNNNNN.png");
  sub->add_option("--fps", o->fps, "video frame rate")->capture_default_str();
  sub->add_option("--crf", o->crf, "x264 quality (0 lossless .. 51)")->capture_default_str();
  sub->add_option("--preset", o->preset, "x264 preset (ultrafast .. veryslow)")->capture_default_str();
  add_frame_options(*sub, o->frame);
  sub->callback([o] { run_render(*o); });
}

void add_bench_render_command(CLI::App& bench) {
  auto o = std::make_shared<BenchRenderCli>();
  CLI::App* sub = bench.add_subcommand(
      "render", "Frames/s of rendering + H.264 encoding with random actions, one thread (LP_NUM_THREADS=0)");
  sub->add_option("--env", o->env, "environment id (see `seac envs`)")->required();
  sub->add_option("--env-arg", o->env_args, "environment parameter override key=value (repeatable)");
  sub->add_option("--frames", o->frames, "frames to render")->capture_default_str();
  sub->add_option("--seed", o->seed, "seed")->capture_default_str();
  sub->add_option("--preset", o->preset, "x264 preset")->capture_default_str();
  sub->add_option("--crf", o->crf, "x264 quality")->capture_default_str();
  sub->add_flag("--no-encode", o->no_encode, "measure rendering alone");
  sub->add_flag("--json", o->json, "print one JSON object");
  add_frame_options(*sub, o->frame);
  sub->callback([o] { run_bench_render(*o); });
}

}  // namespace seac::cli
