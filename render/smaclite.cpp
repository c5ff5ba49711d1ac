#include "render/smaclite.h"

#include <algorithm>
#include <cmath>

#include "render/raster.h"
#include "sim/smaclite/smaclite_env.h"

namespace seac::render {

namespace {

namespace sc = sim::smaclite;

// First pixel whose centre is >= v (raster.h's covering rule).
int first_center_at_or_after(double v) { return static_cast<int>(std::ceil(v - 0.5)); }

Rgb terrain_colour(sc::Terrain t) {
  switch (t) {
    case sc::Terrain::kNormal: return smaclite_colour::kNormal;
    case sc::Terrain::kCliff: return smaclite_colour::kCliff;
    case sc::Terrain::kNone: break;
  }
  return smaclite_colour::kNone;
}

// The pixels whose centres lie in the ring r_in <= d < r_out around (cx, cy).
void fill_ring(Image& img, double cx, double cy, double r_in, double r_out, Rgb c) {
  if (r_out <= 0) return;
  r_in = std::max(r_in, 0.0);
  const int ya = std::max(first_center_at_or_after(cy - r_out), 0);
  const int yb = std::min(first_center_at_or_after(cy + r_out), img.height());
  const int xa = std::max(first_center_at_or_after(cx - r_out), 0);
  const int xb = std::min(first_center_at_or_after(cx + r_out), img.width());
  const double in2 = r_in * r_in, out2 = r_out * r_out;
  for (int y = ya; y < yb; ++y) {
    const double dy = y + 0.5 - cy;
    for (int x = xa; x < xb; ++x) {
      const double dx = x + 0.5 - cx;
      const double d2 = dx * dx + dy * dy;
      if (d2 >= in2 && d2 < out2) img.set(x, y, c);
    }
  }
}

}  // namespace

void scene_of(const sim::SmacliteEnv& env, SmacliteScene& out) {
  const sc::World& w = env.world();
  const sc::MapInfo& m = w.map();
  out.width = m.width;
  out.height = m.height;
  out.terrain.assign(static_cast<std::size_t>(m.width) * static_cast<std::size_t>(m.height), sc::Terrain::kNone);
  for (int y = 0; y < m.height && y < static_cast<int>(m.terrain.size()); ++y) {
    const auto& row = m.terrain[static_cast<std::size_t>(y)];
    for (int x = 0; x < m.width && x < static_cast<int>(row.size()); ++x)
      out.terrain[static_cast<std::size_t>(y) * m.width + x] = row[static_cast<std::size_t>(x)];
  }
  const std::vector<sc::Unit>& units = w.units();
  out.units.clear();
  out.slot.assign(units.size(), -1);
  for (std::size_t i = 0; i < units.size(); ++i) {
    const sc::Unit& u = units[i];
    if (!u.alive || !(u.hp > 0)) continue;  // upstream draws the living units only
    const sc::UnitType& t = w.type_of(u);
    SmacliteScene::Unit d;
    d.id = u.id;
    d.x = u.pos.x;
    d.y = u.pos.y;
    d.radius = t.radius();
    d.ally = u.faction == sc::Faction::kAlly;
    d.air = t.plane == sc::Plane::kAir;
    d.healer = t.combat_type == sc::CombatType::kHealing;
    d.hp = u.hp;
    d.max_hp = t.hp;
    d.shield = u.shield;
    d.max_shield = t.shield;
    d.target = u.target;  // a unit id for now
    out.slot[i] = static_cast<int>(out.units.size());
    out.units.push_back(d);
  }
  for (SmacliteScene::Unit& d : out.units) {
    const int t = d.target;
    d.target = t >= 0 && t < static_cast<int>(out.slot.size()) ? out.slot[static_cast<std::size_t>(t)] : -1;
  }
}

void native_size(const SmacliteScene& s, int& width, int& height) {
  constexpr int kTile = 32;  // upstream's TILE_SIZE
  width = std::clamp(kTile * s.width, 2, kMaxFrameSide) / 2 * 2;
  height = std::clamp(kTile * s.height, 2, kMaxFrameSide) / 2 * 2;
}

SmacliteLayout fit_view(double left, double bottom, double right, double top, int frame_width, int frame_height) {
  SmacliteLayout l;
  const double w = std::max(right - left, 1e-9), h = std::max(top - bottom, 1e-9);
  l.scale = std::min(frame_width / w, frame_height / h);
  l.left = left;
  l.top = top;
  l.x0 = (frame_width - l.scale * w) / 2;
  l.y0 = (frame_height - l.scale * h) / 2;
  return l;
}

SmacliteLayout layout_of(const SmacliteScene& s, SmacliteCamera camera, int frame_width, int frame_height) {
  int x0 = 0, y0 = 0, x1 = std::max(s.width, 1), y1 = std::max(s.height, 1);  // cells [x0, x1) x [y0, y1)
  if (camera == SmacliteCamera::kTop) {
    int bx0 = s.width, by0 = s.height, bx1 = 0, by1 = 0;
    for (int y = 0; y < s.height; ++y)
      for (int x = 0; x < s.width; ++x)
        if (s.terrain[static_cast<std::size_t>(y) * s.width + x] != sc::Terrain::kNone) {
          bx0 = std::min(bx0, x);
          by0 = std::min(by0, y);
          bx1 = std::max(bx1, x + 1);
          by1 = std::max(by1, y + 1);
        }
    if (bx0 < bx1) {  // grown by a cell, within the map
      x0 = std::max(bx0 - 1, 0);
      y0 = std::max(by0 - 1, 0);
      x1 = std::min(bx1 + 1, s.width);
      y1 = std::min(by1 + 1, s.height);
    }
  }
  return fit_view(x0, y0, x1, y1, frame_width, frame_height);
}

SmacliteBars bars_of(const SmacliteScene::Unit& u, const SmacliteLayout& l) {
  const double cx = l.px(u.x), cy = l.py(u.y), r = u.radius * l.scale;
  const double half = std::max(r, 2.0);  // at least 4 pixels wide
  const int thick = std::max(2, static_cast<int>(std::lround(0.12 * l.scale)));
  const int gap = std::max(1, static_cast<int>(std::lround(0.05 * l.scale)));
  SmacliteBars b;
  b.x0 = first_center_at_or_after(cx - half);
  b.x1 = first_center_at_or_after(cx + half);
  const int width = b.x1 - b.x0;
  auto filled = [width](double v, double max) {
    if (!(max > 0)) return 0;
    return std::clamp(static_cast<int>(std::lround(width * (v / max))), 0, width);
  };
  b.hp_y1 = first_center_at_or_after(cy - r) - gap;
  b.hp_y0 = b.hp_y1 - thick;
  b.hp_fill = filled(u.hp, u.max_hp);
  if (u.hp > 0 && b.hp_fill == 0) b.hp_fill = std::min(1, width);
  b.shield = u.max_shield > 0;
  if (b.shield) {
    b.shield_y1 = b.hp_y0;
    b.shield_y0 = b.shield_y1 - thick;
    b.shield_fill = filled(u.shield, u.max_shield);
  }
  return b;
}

void draw(const SmacliteScene& s, Image& img, SmacliteCamera camera) {
  namespace col = smaclite_colour;
  img.fill(col::kOutside);
  const SmacliteLayout l = layout_of(s, camera, img.width(), img.height());

  // Terrain: cell (x, y) covers the pixels between the cell's edges, so the
  // cells tile the map without gaps or overlaps.
  for (int y = 0; y < s.height; ++y) {
    const int y0 = first_center_at_or_after(l.py(y + 1)), y1 = first_center_at_or_after(l.py(y));
    int x = 0;
    while (x < s.width) {  // runs of one kind of terrain
      const sc::Terrain t = s.terrain[static_cast<std::size_t>(y) * s.width + x];
      int x_end = x + 1;
      while (x_end < s.width && s.terrain[static_cast<std::size_t>(y) * s.width + x_end] == t) ++x_end;
      raster::fill_rect(img, first_center_at_or_after(l.px(x)), y0, first_center_at_or_after(l.px(x_end)), y1,
                        terrain_colour(t));
      x = x_end;
    }
  }

  // Attack lines under the units.
  const double line_width = std::max(1.0, 0.08 * l.scale);
  for (const SmacliteScene::Unit& u : s.units) {
    if (u.target < 0) continue;
    const SmacliteScene::Unit& t = s.units[static_cast<std::size_t>(u.target)];
    const Rgb c = u.healer ? col::kHeal : u.ally ? col::kAllyDark : col::kEnemyDark;
    raster::line(img, l.px(u.x), l.py(u.y), l.px(t.x), l.py(t.y), line_width, c);
  }

  // Ground units, then the air above them.
  for (int pass = 0; pass < 2; ++pass) {
    for (const SmacliteScene::Unit& u : s.units) {
      if (u.air != (pass == 1)) continue;
      const double cx = l.px(u.x), cy = l.py(u.y), r = u.radius * l.scale;
      const Rgb body = u.ally ? col::kAlly : col::kEnemy;
      const Rgb dark = u.ally ? col::kAllyDark : col::kEnemyDark;
      if (u.air) {
        const double ring = std::max(2.0, 0.3 * r);
        fill_ring(img, cx, cy, r - ring, r, body);
        continue;
      }
      const double rim = r >= 4 ? std::max(1.0, 0.12 * r) : 0.0;
      raster::fill_ellipse(img, cx, cy, r, r, rim > 0 ? dark : body);
      if (rim > 0) raster::fill_ellipse(img, cx, cy, r - rim, r - rim, body);
    }
  }

  // Health (and shield) bars on top.
  for (const SmacliteScene::Unit& u : s.units) {
    const SmacliteBars b = bars_of(u, l);
    raster::fill_rect(img, b.x0, b.hp_y0, b.x1, b.hp_y1, col::kBarEmpty);
    raster::fill_rect(img, b.x0, b.hp_y0, b.x0 + b.hp_fill, b.hp_y1, col::kHp);
    if (b.shield) {
      raster::fill_rect(img, b.x0, b.shield_y0, b.x1, b.shield_y1, col::kBarEmpty);
      raster::fill_rect(img, b.x0, b.shield_y0, b.x0 + b.shield_fill, b.shield_y1, col::kShield);
    }
  }
}

}  // namespace seac::render
