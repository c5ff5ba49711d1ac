// Frames of known SMAClite states: the map's terrain cell by cell with +y up,
// allies and enemies in their colours at their positions and radii, air
// units as rings, health and shield bars proportional to hp and shield, attack
// lines, dead units left out; frames deterministic and the world unchanged;
// `seac render`, `seac view` and `seac train --video-every` on smaclite ids.
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "render/env_renderer.h"
#include "render/record.h"
#include "render/smaclite.h"
#include "render/video.h"
#include "sim/registry.h"
#include "sim/smaclite/smaclite_env.h"
#include "tests/render/dump.h"

using seac::render::Image;
using seac::render::Rgb;
using seac::render::SmacliteLayout;
using json = nlohmann::json;
namespace col = seac::render::smaclite_colour;
namespace fs = std::filesystem;

namespace {

std::string str(Rgb c) {
  return "(" + std::to_string(c.r) + "," + std::to_string(c.g) + "," + std::to_string(c.b) + ")";
}

#define CHECK_PIXEL(img, x, y, expected)                                                                          \
  do {                                                                                                            \
    INFO("pixel (" << (x) << ", " << (y) << ") is " << str((img).at((x), (y))) << ", expected " << str(expected)); \
    CHECK((img).at((x), (y)) == (expected));                                                                      \
  } while (0)

// The pixel holding map point (x, y).
int pix(double v) { return static_cast<int>(std::floor(v)); }

Image render(const seac::sim::Env& env, int width, int height, const std::string& camera = "") {
  seac::render::RenderOptions o;
  o.width = width;
  o.height = height;
  o.camera = camera;
  seac::render::EnvRenderer r(env, o);
  Image img;
  r.render(env, img);
  return img;
}

json& unit(json& s, int id) { return s["units"][static_cast<std::size_t>(id)]; }

void place(json& s, int id, double x, double y) { unit(s, id)["pos"] = {x, y}; }

// 3m (ids 0-2 allies, 3-5 enemies), 640 x 480. SIMPLE's ground is the band
// y 8..23 (16 rows), so the default camera frames y 7..25 and x 0..32: 20
// pixels per map unit, map (x, y) -> pixel (20 x, 560 - 20 y).
//   ally 0 at (8, 12), full hp          enemy 3 at (24, 20), full hp
//   ally 1 at (12, 20), hp 18 of 45,    enemy 4 at (24, 12), targets ally 0
//          targets enemy 3              enemy 5 at (20, 16), hp 30
//   ally 2 dead at (16, 16)
json battle(const seac::sim::Env& env) {
  json s = env.state();
  place(s, 0, 8, 12);
  place(s, 1, 12, 20);
  unit(s, 1)["hp"] = 18.0;
  unit(s, 1)["target"] = 3;
  place(s, 2, 16, 16);
  unit(s, 2)["alive"] = false;
  unit(s, 2)["hp"] = 0.0;
  place(s, 3, 24, 20);
  place(s, 4, 24, 12);
  unit(s, 4)["target"] = 0;
  place(s, 5, 20, 16);
  unit(s, 5)["hp"] = 30.0;
  for (int id = 0; id < 6; ++id) unit(s, id)["velocity"] = {0.0, 0.0};
  return s;
}

struct Bar {
  int row = -1, x0 = 0, x1 = 0;  // [x0, x1) on `row`
  int filled = 0;                // pixels of `fill` colour
};

// The first bar pixel (`fill` or kBarEmpty) straight above pixel (x, y),
// searching at most `reach` rows up, and the extent of that bar's row.
Bar bar_above(const Image& img, int x, int y, Rgb fill, int reach = 40) {
  Bar b;
  auto is_bar = [&](int px, int py) { return img.at(px, py) == fill || img.at(px, py) == col::kBarEmpty; };
  for (int py = y; py >= 0 && py > y - reach; --py)
    if (is_bar(x, py)) {
      b.row = py;
      break;
    }
  if (b.row < 0) return b;
  b.x0 = x;
  while (b.x0 > 0 && is_bar(b.x0 - 1, b.row)) --b.x0;
  b.x1 = x;
  while (b.x1 < img.width() && is_bar(b.x1, b.row)) ++b.x1;
  for (int px = b.x0; px < b.x1; ++px) b.filled += img.at(px, b.row) == fill;
  return b;
}

int count(const Image& img, Rgb c) {
  int n = 0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) n += img.at(x, y) == c;
  return n;
}

}  // namespace

TEST_CASE("SMAClite frames: units in their faction's colour at their positions and radii", "[render][smaclite]") {
  auto env = seac::sim::make_env("smaclite-3m-v0");
  env->set_state(battle(*env));
  const Image img = render(*env, 640, 480);
  dump_frame(img, "smaclite_battle");
  REQUIRE(img.width() == 640);
  REQUIRE(img.height() == 480);
  seac::render::SmacliteScene scene;
  seac::render::scene_of(dynamic_cast<const seac::sim::SmacliteEnv&>(*env), scene);
  const SmacliteLayout l = seac::render::layout_of(scene, seac::render::SmacliteCamera::kTop, 640, 480);
  CHECK(l.scale == 20);
  CHECK(l.px(8) == 160);
  CHECK(l.py(12) == 320);
  // Centres.
  CHECK_PIXEL(img, 160, 320, col::kAlly);   // ally 0 (8, 12)
  CHECK_PIXEL(img, 240, 160, col::kAlly);   // ally 1 (12, 20)
  CHECK_PIXEL(img, 480, 160, col::kEnemy);  // enemy 3 (24, 20)
  CHECK_PIXEL(img, 480, 320, col::kEnemy);  // enemy 4 (24, 12)
  CHECK_PIXEL(img, 400, 240, col::kEnemy);  // enemy 5 (20, 16)
  // A marine's radius is 0.375 = 7.5 px: the body to 6.5 px, a one-pixel
  // darker rim, then the ground. Along row 320 (centre 320.5, 0.5 px below
  // ally 0's centre) to the left: pixel 154 is 5.5 px out, 153 6.5, 152 7.5.
  CHECK_PIXEL(img, 154, 320, col::kAlly);
  CHECK_PIXEL(img, 153, 320, col::kAllyDark);
  CHECK_PIXEL(img, 152, 320, col::kNormal);
  // Below it (rows 325, 326, 327 are 5.5, 6.5, 7.5 px out).
  CHECK_PIXEL(img, 160, 325, col::kAlly);
  CHECK_PIXEL(img, 160, 326, col::kAllyDark);
  CHECK_PIXEL(img, 160, 327, col::kNormal);
  CHECK_PIXEL(img, 480, 166, col::kEnemyDark);
  CHECK_PIXEL(img, 480, 167, col::kNormal);
  // The ground band y 8..23: pixel rows 80..399.
  CHECK_PIXEL(img, 0, 79, col::kNone);
  CHECK_PIXEL(img, 0, 80, col::kNormal);
  CHECK_PIXEL(img, 639, 399, col::kNormal);
  CHECK_PIXEL(img, 639, 400, col::kNone);
  CHECK(count(img, col::kOutside) == 0);  // the map reaches past the frame's top and bottom
  // Moving a unit moves its disc; the frame is redrawn from scratch.
  json s = battle(*env);
  place(s, 5, 20, 10);
  env->set_state(s);
  const Image moved = render(*env, 640, 480);
  CHECK_PIXEL(moved, 400, 240, col::kNormal);
  CHECK_PIXEL(moved, 400, 360, col::kEnemy);

  // The `map` camera: the whole 32 x 32 map, 480 x 480 pixels from x = 80,
  // 15 pixels per unit, map (x, y) -> pixel (80 + 15 x, 15 (32 - y)), with
  // a border beside it.
  const Image whole = render(*env, 640, 480, "map");
  dump_frame(whole, "smaclite_battle_map");
  CHECK_PIXEL(whole, 200, 300, col::kAlly);   // ally 0 (8, 12)
  CHECK_PIXEL(whole, 440, 180, col::kEnemy);  // enemy 3 (24, 20)
  CHECK_PIXEL(whole, 0, 0, col::kOutside);
  CHECK_PIXEL(whole, 79, 240, col::kOutside);
  CHECK_PIXEL(whole, 560, 479, col::kOutside);
  CHECK_PIXEL(whole, 80, 240, col::kNormal);  // map (0, 16)
  CHECK_PIXEL(whole, 80, 479, col::kNone);    // map (0, 0)
}

TEST_CASE("SMAClite frames: dead units are not drawn", "[render][smaclite]") {
  auto env = seac::sim::make_env("smaclite-3m-v0");
  json s = battle(*env);
  env->set_state(s);
  Image img = render(*env, 640, 480);
  // Ally 2 lies dead at (16, 16) = pixel (320, 240): ground there, and no bar above.
  for (int dy = -25; dy <= 10; ++dy)
    for (int dx = -10; dx <= 10; ++dx) CHECK_PIXEL(img, 320 + dx, 240 + dy, col::kNormal);
  // Alive again at full health, it is there, with its bar.
  unit(s, 2)["alive"] = true;
  unit(s, 2)["hp"] = 45.0;
  env->set_state(s);
  img = render(*env, 640, 480);
  CHECK_PIXEL(img, 320, 240, col::kAlly);
  const Bar b = bar_above(img, 320, 240, col::kHp);
  CHECK(b.row >= 0);
  CHECK(b.filled == 15);
}

TEST_CASE("SMAClite frames: health bars are the unit's width and proportional to hp", "[render][smaclite]") {
  auto env = seac::sim::make_env("smaclite-3m-v0");
  json s = battle(*env);
  // Ally 1 at (12, 20) = pixel (240, 160), 15 pixels wide (its diameter).
  for (double hp : {45.0, 36.0, 22.5, 18.0, 9.0, 4.5, 1.0}) {
    unit(s, 1)["hp"] = hp;
    env->set_state(s);
    const Image img = render(*env, 640, 480);
    const Bar b = bar_above(img, 240, 160, col::kHp);
    INFO("hp " << hp << ": bar row " << b.row << ", columns " << b.x0 << ".." << b.x1 << ", " << b.filled
               << " filled");
    REQUIRE(b.row >= 0);
    CHECK(b.row < 160 - 7);  // above the disc (radius 7.5 px)
    CHECK(b.x1 - b.x0 == 15);
    CHECK((b.x0 + b.x1) / 2.0 == Approx(240).margin(1));  // centred on the unit
    // Proportional, rounded to pixels (a living unit shows at least one).
    auto expected = [hp](int width) { return std::max(1L, std::lround(width * hp / 45)); };
    CHECK(b.filled == expected(15));
    // The filled part is on the left, the empty part after it.
    for (int x = b.x0; x < b.x1; ++x) CHECK_PIXEL(img, x, b.row, x < b.x0 + b.filled ? col::kHp : col::kBarEmpty);
    // At twice the resolution (40 px per unit, ally 1 at (480, 320)), twice as long.
    const Image big = render(*env, 1280, 960);
    const Bar b2 = bar_above(big, 480, 320, col::kHp, 80);
    REQUIRE(b2.row >= 0);
    CHECK(b2.x1 - b2.x0 == 30);
    CHECK(b2.filled == expected(30));
  }
  // hp is the only thing that changes the bar: a marine without shields has
  // no shield bar (nothing blue anywhere).
  env->set_state(s);
  CHECK(count(render(*env, 640, 480), col::kShield) == 0);
}

TEST_CASE("SMAClite frames: units with shields get a shield bar above the hp bar", "[render][smaclite]") {
  auto env = seac::sim::make_env("smaclite-2s3z-v0");
  json s = env->state();
  int stalker = -1;
  for (std::size_t i = 0; i < s["units"].size(); ++i)
    if (s["units"][i]["type"] == "STALKER" && s["units"][i]["faction"] == "ALLY") stalker = static_cast<int>(i);
  REQUIRE(stalker >= 0);
  place(s, stalker, 16, 10);  // away from both groups: pixel (320, 360)
  unit(s, stalker)["hp"] = 60.0;      // of 80
  unit(s, stalker)["shield"] = 20.0;  // of 80
  env->set_state(s);
  const Image img = render(*env, 640, 480);
  dump_frame(img, "smaclite_shields");
  CHECK_PIXEL(img, 320, 360, col::kAlly);
  const Bar hp = bar_above(img, 320, 360, col::kHp);
  REQUIRE(hp.row >= 0);
  // The stalker's diameter, 1.25 = 25 px.
  const int width = hp.x1 - hp.x0;
  CHECK(width == 25);
  CHECK(hp.filled == std::lround(width * 60.0 / 80));
  const Bar shield = bar_above(img, 320, hp.row - 1, col::kShield);
  REQUIRE(shield.row >= 0);
  CHECK(shield.row < hp.row);
  CHECK(shield.row >= hp.row - 6);  // right above
  CHECK(shield.x0 == hp.x0);
  CHECK(shield.x1 == hp.x1);
  CHECK(shield.filled == std::lround(width * 20.0 / 80));
  // No shield left: the bar is there, empty.
  unit(s, stalker)["shield"] = 0.0;
  env->set_state(s);
  const Image empty = render(*env, 640, 480);
  const Bar none = bar_above(empty, 320, hp.row - 1, col::kShield);
  REQUIRE(none.row == shield.row);
  CHECK(none.filled == 0);
  CHECK(none.x1 - none.x0 == width);
}

TEST_CASE("SMAClite frames: attack lines from each unit with a target to it", "[render][smaclite]") {
  auto env = seac::sim::make_env("smaclite-3m-v0");
  json s = battle(*env);
  env->set_state(s);
  Image img = render(*env, 640, 480);
  // Ally 1 (12, 20) -> enemy 3 (24, 20) along row 160 (1.6 px wide: rows
  // 159 and 160), in the ally's dark colour; enemy 4 (24, 12) -> ally 0
  // (8, 12) along row 320 in the enemy's.
  for (int x : {280, 360, 440}) {
    CHECK_PIXEL(img, x, 159, col::kAllyDark);
    CHECK_PIXEL(img, x, 160, col::kAllyDark);
    CHECK_PIXEL(img, x, 158, col::kNormal);
    CHECK_PIXEL(img, x, 161, col::kNormal);
  }
  for (int x : {200, 320, 440}) CHECK_PIXEL(img, x, 320, col::kEnemyDark);
  // Units are drawn over the line's ends.
  CHECK_PIXEL(img, 480, 160, col::kEnemy);
  CHECK_PIXEL(img, 160, 320, col::kAlly);
  // Without targets, no lines.
  unit(s, 1)["target"] = nullptr;
  unit(s, 4)["target"] = nullptr;
  env->set_state(s);
  img = render(*env, 640, 480);
  CHECK_PIXEL(img, 360, 160, col::kNormal);
  CHECK_PIXEL(img, 320, 320, col::kNormal);
  CHECK(count(img, col::kAllyDark) < 200);  // only the rims remain
  // A target that is dead draws no line.
  unit(s, 4)["target"] = 2;  // ally 2 is dead
  env->set_state(s);
  const Image dead_target = render(*env, 640, 480);
  CHECK(std::equal(dead_target.data(), dead_target.data() + dead_target.size_bytes(), img.data()));
}

TEST_CASE("SMAClite frames: air units are rings over what lies below", "[render][smaclite]") {
  auto env = seac::sim::make_env("smaclite-mmm-v0");
  json s = env->state();
  int medivac = -1, enemy_marine = -1;
  for (std::size_t i = 0; i < s["units"].size(); ++i) {
    const json& u = s["units"][i];
    if (u["type"] == "MEDIVAC" && u["faction"] == "ALLY") medivac = static_cast<int>(i);
    if (u["type"] == "MARINE" && u["faction"] == "ENEMY" && enemy_marine < 0) enemy_marine = static_cast<int>(i);
  }
  REQUIRE(medivac >= 0);
  REQUIRE(enemy_marine >= 0);
  place(s, medivac, 16, 10);  // pixel (320, 360), radius 0.75 = 15 px, ring 4.5 px
  env->set_state(s);
  Image img = render(*env, 640, 480);
  CHECK_PIXEL(img, 320, 360, col::kNormal);  // the ground shows through its middle
  CHECK_PIXEL(img, 333, 360, col::kAlly);    // 13.5 px out: on the ring
  CHECK_PIXEL(img, 320, 373, col::kAlly);
  CHECK_PIXEL(img, 307, 360, col::kAlly);
  CHECK_PIXEL(img, 329, 360, col::kNormal);  // 9.5 px out: inside the ring
  CHECK_PIXEL(img, 336, 360, col::kNormal);  // 16.5 px out
  // A ground unit below it is drawn under the ring.
  place(s, enemy_marine, 16, 10);
  env->set_state(s);
  img = render(*env, 640, 480);
  dump_frame(img, "smaclite_medivac");
  CHECK_PIXEL(img, 320, 360, col::kEnemy);
  CHECK_PIXEL(img, 333, 360, col::kAlly);
}

TEST_CASE("SMAClite frames: terrain cell by cell, +y up, cliffs distinct", "[render][smaclite]") {
  // The corridor map is not symmetric top to bottom: every cell's centre
  // pixel has its terrain's colour, so the picture is the map the right way up.
  auto env = seac::sim::make_env("smaclite-corridor-v0");
  const auto& sm = dynamic_cast<const seac::sim::SmacliteEnv&>(*env);
  const auto& map = sm.world().map();
  const Image img = render(*env, 512, 512);  // 16 px per cell
  dump_frame(img, "smaclite_corridor");
  seac::render::SmacliteScene scene;
  seac::render::scene_of(sm, scene);
  // Its ground reaches x 1..30 and y 1..30: grown by a cell, the whole map.
  const SmacliteLayout l = seac::render::layout_of(scene, seac::render::SmacliteCamera::kTop, 512, 512);
  REQUIRE(l.scale == 16);
  REQUIRE(l.px(0) == 0);
  REQUIRE(l.py(32) == 0);
  int checked = 0, normal = 0, none = 0;
  for (int y = 0; y < map.height; ++y)
    for (int x = 0; x < map.width; ++x) {
      bool near_unit = false;
      for (const auto& u : sm.world().units())
        near_unit = near_unit || std::hypot(u.pos.x - (x + 0.5), u.pos.y - (y + 0.5)) < 3;
      if (near_unit) continue;
      const auto t = map.terrain[static_cast<std::size_t>(y)][static_cast<std::size_t>(x)];
      const Rgb want = t == seac::sim::smaclite::Terrain::kNormal ? col::kNormal
                       : t == seac::sim::smaclite::Terrain::kCliff ? col::kCliff
                                                                   : col::kNone;
      INFO("cell (" << x << ", " << y << ")");
      CHECK_PIXEL(img, pix(l.px(x + 0.5)), pix(l.py(y + 0.5)), want);
      ++checked;
      normal += want == col::kNormal;
      none += want == col::kNone;
    }
  CHECK(checked > 900);
  CHECK(normal > 200);
  CHECK(none > 200);
  // corridor.slt's second line (y = 30) is ground at x 20..29 only: near
  // the top of the frame.
  CHECK_PIXEL(img, 21 * 16 + 8, 1 * 16 + 8, col::kNormal);
  CHECK_PIXEL(img, 5 * 16 + 8, 1 * 16 + 8, col::kNone);
  CHECK_PIXEL(img, 5 * 16 + 8, 30 * 16 + 8, col::kNormal);  // y = 1, x = 5: the bottom-left room

  // Cliffs (no shipped map has one): a hand-made 3 x 2 scene, bottom row
  // normal, cliff, none; top row none, normal, cliff.
  seac::render::SmacliteScene cells;
  cells.width = 3;
  cells.height = 2;
  using T = seac::sim::smaclite::Terrain;
  cells.terrain = {T::kNormal, T::kCliff, T::kNone, T::kNone, T::kNormal, T::kCliff};
  Image small(60, 40);
  seac::render::draw(cells, small, seac::render::SmacliteCamera::kMap);
  CHECK_PIXEL(small, 10, 30, col::kNormal);
  CHECK_PIXEL(small, 30, 30, col::kCliff);
  CHECK_PIXEL(small, 50, 30, col::kNone);
  CHECK_PIXEL(small, 10, 10, col::kNone);
  CHECK_PIXEL(small, 30, 10, col::kNormal);
  CHECK_PIXEL(small, 50, 10, col::kCliff);
  // Exactly 20 x 20 pixels per cell, no gaps.
  CHECK(count(small, col::kNormal) == 800);
  CHECK(count(small, col::kCliff) == 800);
  CHECK(count(small, col::kNone) == 800);
  CHECK(col::kCliff != col::kNone);
  CHECK(col::kCliff != col::kNormal);
  CHECK(col::kCliff != col::kEnemy);
}

TEST_CASE("SMAClite frames: sizes, two cameras, deterministic, world unchanged", "[render][smaclite]") {
  auto env = seac::sim::make_env("smaclite-3m-v0");
  env->reset(5);
  int w = 0, h = 0;
  REQUIRE(seac::render::native_frame_size(*env, w, h));
  CHECK((w == 1024 && h == 1024));  // upstream's 32-pixel tiles
  for (auto [fw, fh] : {std::pair{640, 480}, std::pair{300, 200}, std::pair{1024, 1024}, std::pair{64, 64}})
    for (const char* camera : {"", "top", "map"}) {
      const Image img = render(*env, fw, fh, camera);
      CHECK(img.width() == fw);
      CHECK(img.height() == fh);
      if (fw < 300) continue;  // too small for whole discs
      CHECK(count(img, col::kAlly) > 0);
      CHECK(count(img, col::kEnemy) > 0);
    }
  seac::render::RenderOptions o;
  o.camera = "perspective";
  CHECK_THROWS_WITH(seac::render::EnvRenderer(*env, o), Catch::Contains("cameras: top, the playable area; map"));

  // Two episodes with the same seeds: the same frames; rendering changes
  // nothing (state and trajectory as without it).
  auto frames_of = [](bool draw) {
    auto e = seac::sim::make_env("smaclite-3m-v0");
    e->reset(11);
    auto policy = seac::render::random_policy(3);
    seac::sim::ActionBuffer a(e->action_space(), static_cast<std::size_t>(e->num_agents()));
    seac::render::RenderOptions ro;
    seac::render::EnvRenderer r(*e, ro);
    std::vector<std::vector<std::uint8_t>> frames;
    Image img;
    for (int t = 0; t < 25 && !e->done() && !e->truncated(); ++t) {
      if (draw) {
        const json before = e->state();
        r.render(*e, img);
        CHECK(e->state() == before);
        frames.emplace_back(img.data(), img.data() + img.size_bytes());
      }
      policy(*e, a);
      e->step(a);
    }
    return std::make_pair(frames, e->state());
  };
  const auto a = frames_of(true), b = frames_of(true), c = frames_of(false);
  CHECK(a.first.size() >= 10);  // random allies lose 3m in 17 steps from this seed
  CHECK(a.first == b.first);
  CHECK(a.second == c.second);
  CHECK(a.first.front() != a.first.back());  // the battle moved
}

namespace {

struct Run {
  int status = -1;
  std::string out;
};

Run run_wrapped(const std::string& wrapper, const std::string& args) {
  REQUIRE(fs::exists(SEAC_BINARY));
  const std::string cmd = wrapper + std::string(SEAC_BINARY) + " " + args + " 2>&1";
  Run r;
  FILE* p = ::popen(cmd.c_str(), "r");
  REQUIRE(p);
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& tag) {
    path = fs::temp_directory_path() / ("seac_smaclite_" + tag + "_" + std::to_string(::getpid()));
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

}  // namespace

TEST_CASE("seac render records a SMAClite battle (MP4, PNG frames, native size)", "[render][smaclite][cli]") {
  TempDir dir("render");
  const std::string mp4 = (dir.path / "3m.mp4").string(), frames = (dir.path / "frames").string();
  Run r = run_wrapped("", "render --env smaclite-3m-v0 --max-steps 5 --seed 1 --width 320 --height 240 --out " + mp4 +
                              " --frames " + frames);
  INFO(r.out);
  REQUIRE(r.status == 0);
  CHECK_THAT(r.out, Catch::Contains("6 frames 320x240"));
  const auto info = seac::render::probe_video(mp4);
  CHECK(info.frames == 6);
  CHECK(info.width == 320);
  const Image first = seac::render::read_png((fs::path(frames) / "frame_000000.png").string());
  CHECK(first.width() == 320);
  CHECK(count(first, col::kAlly) > 20);
  CHECK(count(first, col::kEnemy) > 20);
  CHECK(count(first, col::kHp) > 10);
  // The reset of seed 1 is the library's frame of that state.
  auto env = seac::sim::make_env("smaclite-3m-v0");
  env->reset(1);
  const Image want = render(*env, 320, 240);
  CHECK(std::equal(want.data(), want.data() + want.size_bytes(), first.data()));

  r = run_wrapped("", "render --env smaclite-3m-v0 --native-size --max-steps 1 --out " + mp4);
  INFO(r.out);
  REQUIRE(r.status == 0);
  CHECK(seac::render::probe_video(mp4).width == 1024);
  r = run_wrapped("", "render --env smaclite-3m-v0 --camera side --out " + mp4);
  CHECK(r.status != 0);
  CHECK_THAT(r.out, Catch::Contains("camera 'side'"));
}

TEST_CASE("seac train --video-every records SMAClite battles", "[render][smaclite][cli][video]") {
  TempDir dir("train");
  const std::string run = (dir.path / "run").string();
  const Run r = run_wrapped("", "train --env smaclite-3m-v0 --steps 100 --set log_interval=50 --set eval_interval=100"
                                " --set eval_episodes=1 --set save_interval=100 --video-every 100 --quiet --out " + run);
  INFO(r.out);
  REQUIRE(r.status == 0);
  const std::string mp4 = run + "/videos/step-100.mp4";
  REQUIRE(fs::exists(mp4));
  const auto info = seac::render::probe_video(mp4);
  CHECK(info.width == 640);
  CHECK(info.height == 480);
  CHECK(info.frames >= 2);
}

TEST_CASE("seac view shows a SMAClite battle", "[render][smaclite][cli][viewer]") {
  REQUIRE(std::system("command -v xvfb-run > /dev/null") == 0);
  TempDir dir("view");
  const std::string shot = (dir.path / "shot.png").string();
  const std::string server = std::to_string(100 + (::getpid() + 400) % 800);
  const Run r = run_wrapped("xvfb-run -a -n " + server + " -s '-screen 0 800x600x24' ",
                            "view --env smaclite-3m-v0 --random --step-hz 0 --frames-limit 4 --width 320 --height 240 "
                            "--screenshot " + shot);
  INFO(r.out);
  REQUIRE(r.status == 0);
  CHECK_THAT(r.out, Catch::Contains("4 frames shown"));
  const Image img = seac::render::read_png(shot);
  REQUIRE(img.width() == 320);
  CHECK(count(img, col::kAlly) > 20);
  CHECK(count(img, col::kEnemy) > 20);
  CHECK(count(img, col::kNormal) > 10000);
}
