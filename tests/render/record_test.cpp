// Recording episodes: frame counts, determinism, and the environment's
// trajectory unchanged by rendering.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "render/record.h"
#include "sim/grid/lbf.h"

namespace fs = std::filesystem;

namespace {

seac::sim::LbfConfig lbf_config() {
  seac::sim::LbfConfig cfg;
  cfg.rows = 6;
  cfg.cols = 6;
  cfg.players = 2;
  cfg.max_num_food = 2;
  cfg.min_player_level = {1, 1};
  cfg.max_player_level = {2, 2};
  cfg.min_food_level = {1, 1};
  cfg.max_episode_steps = 20;
  return cfg;
}

struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& tag) {
    path = fs::temp_directory_path() / ("seac_record_" + tag + "_" + std::to_string(::getpid()));
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

}  // namespace

TEST_CASE("recorded episodes: a frame per reset and per step, in the MP4 and as PNGs", "[render][record]") {
  TempDir dir("frames");
  seac::sim::LbfEnv env(lbf_config());
  seac::render::RecordOptions o;
  o.render.width = 128;
  o.render.height = 128;
  o.episodes = 2;
  o.max_steps = 7;
  o.seed = 11;
  o.frames_dir = (dir.path / "png").string();
  const std::string mp4 = (dir.path / "ep.mp4").string();
  const auto res = seac::render::record_episodes(env, seac::render::random_policy(5), mp4, o);
  REQUIRE(res.lengths.size() == 2);
  CHECK(res.lengths[0] <= 7);
  CHECK(res.frames == res.lengths[0] + res.lengths[1] + 2);
  const auto info = seac::render::probe_video(mp4);
  CHECK(info.frames == res.frames);
  CHECK(info.width == 128);
  CHECK(info.height == 128);
  int pngs = 0;
  for (const auto& e : fs::directory_iterator(o.frames_dir)) pngs += e.path().extension() == ".png";
  CHECK(pngs == res.frames);
  const auto first = seac::render::read_png((fs::path(o.frames_dir) / "frame_000000.png").string());
  CHECK(first.width() == 128);
}

TEST_CASE("rendering does not change the environment's trajectory", "[render][record]") {
  TempDir dir("same");
  seac::sim::LbfEnv rendered(lbf_config());
  seac::sim::LbfEnv plain(lbf_config());
  seac::render::RecordOptions o;
  o.render.width = 64;
  o.render.height = 64;
  o.episodes = 3;
  o.seed = 4;
  const auto res = seac::render::record_episodes(rendered, seac::render::random_policy(9),
                                                 (dir.path / "a.mp4").string(), o);

  // The same policy stream and resets without rendering.
  auto policy = seac::render::random_policy(9);
  seac::sim::ActionBuffer actions(plain.action_space(), 2);
  for (int ep = 0; ep < 3; ++ep) {
    if (ep == 0) plain.reset(4);
    else plain.reset();
    int steps = 0;
    do {
      policy(plain, actions);
      plain.step(actions);
      ++steps;
    } while (!plain.done());
    CHECK(steps == res.lengths[static_cast<std::size_t>(ep)]);
  }
  CHECK(rendered.state() == plain.state());
  CHECK(rendered.rng() == plain.rng());

  SECTION("and the same seeds give the same video frames") {
    seac::sim::LbfEnv again(lbf_config());
    o.frames_dir = (dir.path / "b").string();
    seac::render::record_episodes(again, seac::render::random_policy(9), "", o);
    seac::sim::LbfEnv third(lbf_config());
    o.frames_dir = (dir.path / "c").string();
    seac::render::record_episodes(third, seac::render::random_policy(9), "", o);
    for (int k = 0; k < res.frames; k += 7) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%06d.png", k);
      const auto x = seac::render::read_png((dir.path / "b" / name).string());
      const auto y = seac::render::read_png((dir.path / "c" / name).string());
      CHECK(std::equal(x.data(), x.data() + x.size_bytes(), y.data()));
    }
  }
}

TEST_CASE("record rejects bad requests before stepping and leaves no file", "[render][record]") {
  TempDir dir("bad");
  seac::sim::LbfEnv env(lbf_config());
  env.reset(1);
  const auto before = env.state();
  seac::render::RecordOptions o;
  o.render.width = 64;
  o.render.height = 64;
  const std::string mp4 = (dir.path / "x.mp4").string();
  auto policy = seac::render::random_policy(1);

  o.render.width = 0;
  CHECK_THROWS_WITH(seac::render::record_episodes(env, policy, mp4, o), Catch::Contains("width 0"));
  o.render.width = 63;
  CHECK_THROWS_WITH(seac::render::record_episodes(env, policy, mp4, o), Catch::Contains("even"));
  o.render.width = 64;
  o.render.camera = "orbit";
  CHECK_THROWS_WITH(seac::render::record_episodes(env, policy, mp4, o), Catch::Contains("camera 'orbit'"));
  o.render.camera = "";
  CHECK_THROWS_WITH(seac::render::record_episodes(env, policy, (dir.path / "no/x.mp4").string(), o),
                    Catch::Contains("does not exist"));
  o.episodes = 0;
  CHECK_THROWS_WITH(seac::render::record_episodes(env, policy, mp4, o), Catch::Contains("episodes 0"));
  o.episodes = 1;
  // A policy that fails mid-episode: the exception passes through, no video appears.
  int calls = 0;
  seac::render::PolicyFn bad = [&calls](const seac::sim::Env&, seac::sim::ActionBuffer& a) {
    if (++calls == 3) throw std::runtime_error("policy broke");
    a.ints()[0] = a.ints()[1] = 0;
  };
  CHECK_THROWS_WITH(seac::render::record_episodes(env, bad, mp4, o), Catch::Contains("policy broke"));
  CHECK_FALSE(fs::exists(mp4));
  int files = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir.path)) files += e.is_regular_file();
  CHECK(files == 0);
  (void)before;
}
