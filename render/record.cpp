#include "render/record.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <system_error>

#include "sim/rng.h"

namespace seac::render {

PolicyFn random_policy(std::uint64_t seed) {
  auto rng = std::make_shared<sim::Rng>(seed);
  return [rng](const sim::Env& env, sim::ActionBuffer& actions) {
    const sim::ActionSpace& space = env.action_space();
    const int dims = space.dims();
    if (!space.discrete()) {
      for (int a = 0; a < env.num_agents(); ++a)
        for (int d = 0; d < dims; ++d) {
          const double lo = space.low[static_cast<std::size_t>(d)], hi = space.high[static_cast<std::size_t>(d)];
          if (!std::isfinite(lo) || !std::isfinite(hi))
            throw std::runtime_error("random policy: " + env.family() + " has an unbounded action component " +
                                     std::to_string(d));
          actions.floats()[a * dims + d] = static_cast<float>(lo + (hi - lo) * rng->uniform());
        }
      return;
    }
    if (const std::uint8_t* mask = env.action_mask()) {  // uniform over each agent's available actions
      const int n = space.n();
      for (int a = 0; a < env.num_agents(); ++a) {
        const std::uint8_t* m = mask + static_cast<std::size_t>(a) * n;
        std::uint64_t count = 0;
        for (int j = 0; j < n; ++j) count += m[j] != 0;
        if (count == 0)
          throw std::runtime_error("random policy: agent " + std::to_string(a) + " of " + env.family() +
                                   " has no available action");
        std::uint64_t k = rng->below(count);
        int action = 0;
        for (int j = 0; j < n; ++j)
          if (m[j] && k-- == 0) {
            action = j;
            break;
          }
        actions.ints()[a] = action;
      }
      return;
    }
    for (int a = 0; a < env.num_agents(); ++a)
      for (int d = 0; d < dims; ++d)
        actions.ints()[a * dims + d] = static_cast<int>(rng->below(static_cast<std::uint64_t>(space.nvec[d])));
  };
}

void RecordOptions::validate() const {
  check_frame_size(render.width, render.height);
  if (episodes < 1 || episodes > 10000)
    throw std::runtime_error("episodes " + std::to_string(episodes) + " out of range [1, 10000]");
  if (max_steps < 0) throw std::runtime_error("max_steps " + std::to_string(max_steps) + " must be >= 0");
  if (hard_step_cap < 1) throw std::runtime_error("hard_step_cap " + std::to_string(hard_step_cap) + " must be >= 1");
}

namespace {

std::string frame_name(const std::string& dir, int index) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%06d.png", index);
  return (std::filesystem::path(dir) / name).string();
}

}  // namespace

RecordResult record_episodes(sim::Env& env, const PolicyFn& policy, const std::string& mp4_path,
                             const RecordOptions& options) {
  options.validate();
  if (!policy) throw std::runtime_error("record: no policy");
  if (mp4_path.empty() && options.frames_dir.empty())
    throw std::runtime_error("record: neither a video path nor a frames folder was given");

  // Everything that can be checked before the first step is checked here.
  EnvRenderer renderer(env, options.render);
  std::unique_ptr<VideoWriter> video;
  if (!mp4_path.empty()) {
    VideoOptions vo;
    vo.width = options.render.width;
    vo.height = options.render.height;
    vo.fps = options.fps;
    vo.crf = options.crf;
    vo.preset = options.preset;
    video = std::make_unique<VideoWriter>(mp4_path, vo);
  }
  if (!options.frames_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(options.frames_dir, ec);
    if (ec || !std::filesystem::is_directory(options.frames_dir))
      throw std::runtime_error("frames folder '" + options.frames_dir + "' cannot be created" +
                               (ec ? ": " + ec.message() : std::string()));
    check_output_path(frame_name(options.frames_dir, 0));
  }

  RecordResult result;
  Image frame;
  sim::ActionBuffer actions(env.action_space(), static_cast<std::size_t>(env.num_agents()));
  auto emit = [&] {
    renderer.render(env, frame);
    if (video) video->write(frame);
    if (!options.frames_dir.empty()) write_png(frame, frame_name(options.frames_dir, result.frames));
    ++result.frames;
  };

  for (int ep = 0; ep < options.episodes; ++ep) {
    if (ep == 0 && options.seed) env.reset(*options.seed);
    else env.reset();
    std::vector<float> ret(static_cast<std::size_t>(env.num_agents()), 0.0f);
    emit();
    int steps = 0;
    while (true) {
      policy(env, actions);
      env.step(actions);
      ++steps;
      for (int a = 0; a < env.num_agents(); ++a) ret[a] += env.rewards()[a];
      emit();
      if (env.done() || env.truncated()) break;
      if (options.max_steps > 0 && steps >= options.max_steps) break;
      if (steps >= options.hard_step_cap) break;
    }
    result.lengths.push_back(steps);
    result.returns.push_back(std::move(ret));
  }
  if (video) video->finish();
  return result;
}

RecordResult record_episode(sim::Env& env, const PolicyFn& policy, const std::string& mp4_path,
                            const RecordOptions& options) {
  RecordOptions one = options;
  one.episodes = 1;
  return record_episodes(env, policy, mp4_path, one);
}

}  // namespace seac::render
