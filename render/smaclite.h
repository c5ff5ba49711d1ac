// Drawing of SMAClite battles (smaclite-<map>-v0) into RGB frames: a top-down
// picture of the map with +y up (so the terrain reads as its .slt file is
// written; upstream's pygame window, smaclite/env/rendering/renderer.py,
// draws y downwards and so shows the same battle mirrored top to bottom).
// Two cameras: `top` (the default) frames the playable area, the bounding
// box of the cells that are not "none" grown by one cell (the shipped SIMPLE
// maps are half void); `map` frames the whole map, as upstream's window.
// Either is the largest view that fits, centred; a frame of another aspect
// shows more of the map along its longer side, and beyond the map a
// near-black border.
//
// - Terrain, one square per map cell: normal ground upstream's
//   (214, 229, 226); cliffs brown and "none" (no ground) dark slate, both
//   darker than the ground so the walkable area stands out (upstream draws
//   cliffs pure red, which a red enemy would be lost on, and "none" a shade
//   away from the ground).
// - Units as circles of their radius in upstream's faction colours, allies
//   green (56, 179, 73), enemies red (232, 93, 96). A ground unit is a filled
//   disc with a darker rim; an air unit (medivac) a ring only, so what lies
//   below it shows through. Dead units (hp 0, or no longer in upstream's
//   dicts of living units) are not drawn, as upstream skips them.
// - Attack lines: from every drawn unit whose target is a drawn unit, to the
//   target's centre, in the attacker's darker faction colour (healing
//   targets gold), under the units.
// - Health bars above every drawn unit, on top of everything: the unit's
//   diameter wide, hp / max hp of it green over a dark bar; a unit type with
//   a shield (max shield > 0) gets a second, blue bar above it, shield / max
//   shield. A living unit's hp bar shows at least one pixel.
//
// Every shape has exact colours (no anti-aliasing; a pixel is covered when
// its centre is inside). The drawing reads a plain description of the state
// (`SmacliteScene`, built by `scene_of`); the environment is never modified.
#pragma once

#include <cstdint>
#include <vector>

#include "render/image.h"
#include "sim/smaclite/data.h"

namespace seac::sim {
class SmacliteEnv;
}  // namespace seac::sim

namespace seac::render {

namespace smaclite_colour {
constexpr Rgb kNormal{214, 229, 226};  // upstream TERRAIN_COLORS[NORMAL]
constexpr Rgb kCliff{150, 110, 70};
constexpr Rgb kNone{92, 104, 116};
constexpr Rgb kOutside{24, 24, 24};
constexpr Rgb kAlly{56, 179, 73};    // upstream FACTION_COLORS[ALLY]
constexpr Rgb kEnemy{232, 93, 96};   // upstream FACTION_COLORS[ENEMY]
constexpr Rgb kAllyDark{28, 96, 38};     // rims and attack lines
constexpr Rgb kEnemyDark{150, 36, 40};
constexpr Rgb kHeal{230, 180, 0};        // a healer's line to its target
constexpr Rgb kHp{0, 220, 0};
constexpr Rgb kShield{64, 160, 255};
constexpr Rgb kBarEmpty{40, 40, 40};
}  // namespace smaclite_colour

struct SmacliteScene {
  int width = 0, height = 0;  // map units (cells)
  // terrain[y * width + x], y = 0 the bottom row; cells a map leaves out are kNone.
  std::vector<sim::smaclite::Terrain> terrain;
  struct Unit {
    int id = 0;                      // the world's unit id
    double x = 0, y = 0, radius = 0;  // map units
    bool ally = true, air = false, healer = false;
    double hp = 0, max_hp = 0, shield = 0, max_shield = 0;
    int target = -1;  // index into `units` (a drawn unit), -1 none
  };
  std::vector<Unit> units;  // the living units, by id
  std::vector<int> slot;    // scratch: unit id -> index into `units`, -1
};

void scene_of(const sim::SmacliteEnv& env, SmacliteScene& out);

// Upstream's window: 32 pixels per map unit (TILE_SIZE), 1024 x 1024 for
// the shipped 32 x 32 maps.
void native_size(const SmacliteScene& s, int& width, int& height);

enum class SmacliteCamera { kTop, kMap };

// Where the map lands in a frame: `scale` pixels per map unit, map point
// (left, top) at pixel (x0, y0). Pixel coordinates are continuous (pixel
// (i, j) spans [i, i + 1)).
struct SmacliteLayout {
  double scale = 1, x0 = 0, y0 = 0;
  double left = 0, top = 0;
  double px(double x) const { return x0 + (x - left) * scale; }
  double py(double y) const { return y0 + (top - y) * scale; }
};
// The largest view of the map rectangle [left, right] x [bottom, top] that
// fits the frame, centred.
SmacliteLayout fit_view(double left, double bottom, double right, double top, int frame_width, int frame_height);
// The camera's view of the scene's map (kTop: the playable area, see above).
SmacliteLayout layout_of(const SmacliteScene& s, SmacliteCamera camera, int frame_width, int frame_height);

// A unit's health bars in pixels: columns [x0, x1), the hp bar rows
// [hp_y0, hp_y1) with its first `hp_fill` columns filled, and (max shield
// > 0) the shield bar rows [shield_y0, shield_y1) with `shield_fill`.
struct SmacliteBars {
  int x0 = 0, x1 = 0;
  int hp_y0 = 0, hp_y1 = 0, hp_fill = 0;
  bool shield = false;
  int shield_y0 = 0, shield_y1 = 0, shield_fill = 0;
};
SmacliteBars bars_of(const SmacliteScene::Unit& u, const SmacliteLayout& layout);

// Draws the scene over the whole of `img` (its size is kept).
void draw(const SmacliteScene& s, Image& img, SmacliteCamera camera = SmacliteCamera::kTop);

}  // namespace seac::render
