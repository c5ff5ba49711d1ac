// Recording episodes to video (and PNG frames): the function `seac render`
// and the training loop's `--video-every` call.
//
//   auto policy = seac::render::random_policy(7);
//   seac::render::record_episode(env, policy, "run/videos/update_1000.mp4", {});
//
// A policy writes one joint action (`num_agents * action_space().dims()`
// numbers, agent-major: ints for a discrete space, floats for a Box, as
// Env::step takes) into a buffer sized for the environment, for its current
// observations. The environment is stepped only through `step`/`reset`;
// rendering never changes its trajectory.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "render/env_renderer.h"
#include "render/video.h"
#include "sim/env.h"

namespace seac::render {

using PolicyFn = std::function<void(const sim::Env& env, sim::ActionBuffer& actions)>;

// Uniform random actions from a generator of its own (seeded with `seed`),
// so the environment's generator is untouched: every discrete choice, or
// uniform in a Box (whose bounds must then be finite). In a world with
// action masks (Env::action_mask), uniform over each agent's available
// actions.
PolicyFn random_policy(std::uint64_t seed);

struct RecordOptions {
  RenderOptions render;      // frame size, camera
  int fps = 30;              // video frame rate
  int crf = 23;              // x264 quality
  std::string preset = "ultrafast";
  int episodes = 1;          // 1 .. 10000
  // Steps per episode at most (0: until the environment ends the episode).
  // Episodes also stop at `hard_step_cap` so a world that never ends cannot
  // record forever.
  int max_steps = 0;
  int hard_step_cap = 100000;
  // Seed of the first reset (later episodes continue the generator); unset:
  // the environment is reset with its current generator.
  std::optional<std::uint64_t> seed;
  // If not empty, every frame is also written there as frame_NNNNNN.png
  // (the folder is created).
  std::string frames_dir;

  void validate() const;
};

struct RecordResult {
  int frames = 0;                         // frames per output (video and/or PNGs)
  std::vector<int> lengths;               // steps per episode
  std::vector<std::vector<float>> returns;  // per episode, per agent
};

// Records `options.episodes` episodes: a frame after each reset and after
// every step. With a non-empty `mp4_path` the frames go to an H.264 MP4 of
// the frame size (even sizes only) at `options.fps`, written to a temporary
// file and renamed on success; nothing is left under `mp4_path` on error.
// Throws std::runtime_error (or sim::Error from the environment/policy).
RecordResult record_episodes(sim::Env& env, const PolicyFn& policy, const std::string& mp4_path,
                             const RecordOptions& options);

// One episode (options.episodes is ignored).
RecordResult record_episode(sim::Env& env, const PolicyFn& policy, const std::string& mp4_path,
                            const RecordOptions& options);

}  // namespace seac::render
