#include "sim/smaclite/data.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "sim/env.h"
#include "sim/model_files.h"

namespace seac::sim::smaclite {

using nlohmann::json;

namespace {

// Upstream's MELEE_ATTACK_RANGE (unit_type.py).
constexpr double kMeleeAttackRange = 0.1;

std::string show(const json& v) { return v.dump(); }

[[noreturn]] void fail(const std::string& path, const std::string& field, const std::string& what) {
  throw Error(path + ": " + field + ": " + what);
}

double number(const json& j, const std::string& path, const std::string& field) {
  if (!j.is_number() || j.is_boolean()) fail(path, field, "expected a number, got " + show(j));
  const double v = j.get<double>();
  if (!std::isfinite(v)) fail(path, field, "expected a finite number, got " + show(j));
  return v;
}

double non_negative(const json& j, const std::string& path, const std::string& field) {
  const double v = number(j, path, field);
  if (v < 0) fail(path, field, "must not be negative, got " + show(j));
  return v;
}

int integer(const json& j, const std::string& path, const std::string& field) {
  if (!j.is_number_integer()) fail(path, field, "expected an integer, got " + show(j));
  const auto v = j.get<long long>();
  if (v < -1000000 || v > 1000000) fail(path, field, "out of range: " + show(j));
  return static_cast<int>(v);
}

bool boolean(const json& j, const std::string& path, const std::string& field) {
  if (!j.is_boolean()) fail(path, field, "expected true or false, got " + show(j));
  return j.get<bool>();
}

std::string string(const json& j, const std::string& path, const std::string& field) {
  if (!j.is_string()) fail(path, field, "expected a string, got " + show(j));
  return j.get<std::string>();
}

json parse_json(const std::string& text, const std::string& path) {
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    throw Error(path + ": not valid JSON (" + std::string(e.what()) + ")");
  }
}

const std::vector<std::string>& attribute_names() {
  static const std::vector<std::string> n{"LIGHT",      "ARMORED", "MASSIVE",   "BIOLOGICAL",
                                          "MECHANICAL", "PSIONIC", "STRUCTURE", "HEROIC"};
  return n;
}

Attribute attribute(const json& j, const std::string& path, const std::string& field) {
  const std::string s = string(j, path, field);
  const auto& n = attribute_names();
  const auto it = std::find(n.begin(), n.end(), s);
  if (it == n.end()) fail(path, field, "unknown attribute " + show(j) + " (LIGHT, ARMORED, MASSIVE, BIOLOGICAL, MECHANICAL, PSIONIC, STRUCTURE or HEROIC)");
  return static_cast<Attribute>(it - n.begin());
}

Plane plane(const json& j, const std::string& path, const std::string& field) {
  const std::string s = string(j, path, field);
  if (s == "GROUND") return Plane::kGround;
  if (s == "AIR") return Plane::kAir;
  if (s == "COLOSSUS") return Plane::kColossus;
  fail(path, field, "unknown plane " + show(j) + " (GROUND, AIR or COLOSSUS)");
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot be read");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string stem(const std::string& path) { return std::filesystem::path(path).stem().string(); }

}  // namespace

const char* plane_name(Plane p) {
  switch (p) {
    case Plane::kGround: return "GROUND";
    case Plane::kAir: return "AIR";
    case Plane::kColossus: return "COLOSSUS";
  }
  return "?";
}

const char* combat_type_name(CombatType c) { return c == CombatType::kDamage ? "DAMAGE" : "HEALING"; }

const std::vector<std::string>& standard_unit_names() {
  static const std::vector<std::string> n{"ZERGLING", "BANELING", "SPINE_CRAWLER", "MARINE", "MEDIVAC",
                                          "MARAUDER", "ZEALOT",   "STALKER",       "COLOSSUS"};
  return n;
}

const std::vector<std::string>& terrain_preset_names() {
  static const std::vector<std::string> n{"SIMPLE", "CHECKERBOARD", "NARROW", "RAVINE",
                                          "OCTAGON", "CORRIDOR", "PENTAGON", "ALL_GREEN"};
  return n;
}

UnitType parse_unit_type(const std::string& text, const std::string& path, const std::string& key) {
  const json j = parse_json(text, path);
  if (!j.is_object()) fail(path, "(top level)", "expected an object, got " + show(j));
  UnitType t;
  t.key = key;
  t.name = stem(path);
  for (const char* req : {"hp", "armor", "damage", "cooldown", "speed", "attack_range", "size", "attributes", "valid_targets"})
    if (!j.contains(req)) fail(path, req, "missing");
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    const json& v = it.value();
    if (k == "hp") {
      t.hp = number(v, path, k);
      if (t.hp <= 0) fail(path, k, "must be positive, got " + show(v));
    } else if (k == "armor") {
      t.armor = number(v, path, k);
    } else if (k == "damage") {
      t.damage = non_negative(v, path, k);
    } else if (k == "cooldown") {
      t.cooldown = non_negative(v, path, k);
    } else if (k == "speed") {
      t.speed = non_negative(v, path, k);
    } else if (k == "attack_range") {
      if (v.is_string()) {
        if (v.get<std::string>() != "MELEE") fail(path, k, "expected a number or \"MELEE\", got " + show(v));
        t.attack_range = kMeleeAttackRange;
      } else {
        t.attack_range = non_negative(v, path, k);
      }
    } else if (k == "size") {
      t.size = number(v, path, k);
      if (t.size <= 0) fail(path, k, "must be positive, got " + show(v));
    } else if (k == "attributes") {
      if (!v.is_array()) fail(path, k, "expected a list, got " + show(v));
      for (std::size_t i = 0; i < v.size(); ++i)
        t.attributes |= 1U << static_cast<int>(attribute(v[i], path, k + "[" + std::to_string(i) + "]"));
    } else if (k == "valid_targets") {
      if (!v.is_array()) fail(path, k, "expected a list, got " + show(v));
      for (std::size_t i = 0; i < v.size(); ++i)
        t.valid_targets |= static_cast<std::uint8_t>(1U << static_cast<int>(plane(v[i], path, k + "[" + std::to_string(i) + "]")));
    } else if (k == "shield") {
      t.shield = non_negative(v, path, k);
    } else if (k == "energy") {
      t.energy = non_negative(v, path, k);
    } else if (k == "starting_energy") {
      t.starting_energy = non_negative(v, path, k);
    } else if (k == "attacks") {
      t.attacks = integer(v, path, k);
      if (t.attacks < 1) fail(path, k, "must be at least 1, got " + show(v));
    } else if (k == "combat_type") {
      const std::string s = string(v, path, k);
      if (s == "DAMAGE") t.combat_type = CombatType::kDamage;
      else if (s == "HEALING") t.combat_type = CombatType::kHealing;
      else fail(path, k, "unknown combat type " + show(v) + " (DAMAGE or HEALING)");
    } else if (k == "minimum_scan_range") {
      t.minimum_scan_range = non_negative(v, path, k);
    } else if (k == "bonuses") {
      if (!v.is_object()) fail(path, k, "expected an object, got " + show(v));
      // in the file's order, as upstream adds them
      const auto ordered = nlohmann::ordered_json::parse(text).at("bonuses");
      for (auto b = ordered.begin(); b != ordered.end(); ++b)
        t.bonuses.emplace_back(attribute(json(b.key()), path, k),
                               number(json::parse(b.value().dump()), path, k + "." + b.key()));
    } else if (k == "plane") {
      t.plane = plane(v, path, k);
    } else if (k == "hp_regen") {
      t.hp_regen = non_negative(v, path, k);
    } else if (k == "targeter") {
      const std::string s = string(v, path, k);
      if (s == "STANDARD") t.targeter = TargeterKind::kStandard;
      else if (s == "KAMIKAZE") t.targeter = TargeterKind::kKamikaze;
      else if (s == "LASER_BEAM") t.targeter = TargeterKind::kLaserBeam;
      else if (s == "HEAL") t.targeter = TargeterKind::kHeal;
      else fail(path, k, "unknown targeter " + show(v) + " (STANDARD, KAMIKAZE, LASER_BEAM or HEAL)");
    } else if (k == "targeter_kwargs") {
      if (!v.is_object()) fail(path, k, "expected an object, got " + show(v));
    } else if (k == "name") {
      // upstream overwrites it with the file's stem
    } else {
      fail(path, k, "unknown field");
    }
  }
  const json kw = j.value("targeter_kwargs", json::object());
  auto kwarg = [&](const char* name) {
    if (!kw.contains(name)) fail(path, std::string("targeter_kwargs.") + name, "missing");
    return number(kw.at(name), path, std::string("targeter_kwargs.") + name);
  };
  auto only = [&](std::initializer_list<const char*> names) {
    for (auto it = kw.begin(); it != kw.end(); ++it)
      if (std::none_of(names.begin(), names.end(), [&](const char* n) { return it.key() == n; }))
        fail(path, "targeter_kwargs." + it.key(), "unknown argument for this targeter");
  };
  switch (t.targeter) {
    case TargeterKind::kKamikaze:
      only({"radius"});
      t.kamikaze_radius = kwarg("radius");
      break;
    case TargeterKind::kLaserBeam:
      only({"width", "height"});
      t.beam_width = kwarg("width");
      t.beam_height = kwarg("height");
      break;
    default:
      only({});
  }
  if (t.combat_type == CombatType::kHealing && t.targeter != TargeterKind::kHeal)
    fail(path, "targeter", "a HEALING unit needs the HEAL targeter");
  return t;
}

std::vector<std::vector<Terrain>> parse_terrain(const std::string& text, const std::string& path) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    // upstream strips each line
    const auto b = line.find_first_not_of(" \t\r\n\f\v");
    const auto e = line.find_last_not_of(" \t\r\n\f\v");
    lines.push_back(b == std::string::npos ? std::string() : line.substr(b, e - b + 1));
  }
  while (!lines.empty() && lines.back().empty()) lines.pop_back();
  if (lines.empty()) fail(path, "terrain", "no rows");
  std::vector<std::vector<Terrain>> rows;
  for (std::size_t r = lines.size(); r-- > 0;) {
    std::vector<Terrain> row;
    for (std::size_t c = 0; c < lines[r].size(); ++c) {
      const char ch = lines[r][c];
      if (ch == '_') row.push_back(Terrain::kNormal);
      else if (ch == 'C') row.push_back(Terrain::kCliff);
      else if (ch == 'X') row.push_back(Terrain::kNone);
      else fail(path, "line " + std::to_string(r + 1) + " column " + std::to_string(c + 1),
                std::string("unknown terrain '") + ch + "' ('_' normal, 'C' cliff, 'X' none)");
    }
    if (!rows.empty() && row.size() != rows.front().size())
      fail(path, "line " + std::to_string(r + 1), "has " + std::to_string(row.size()) + " cells, the others " +
                                                     std::to_string(rows.front().size()));
    rows.push_back(std::move(row));
  }
  if (rows.front().empty()) fail(path, "terrain", "empty rows");
  return rows;
}

MapInfo parse_map(const std::string& text, const std::string& path, const std::string& map_dir) {
  const json j = parse_json(text, path);
  if (!j.is_object()) fail(path, "(top level)", "expected an object, got " + show(j));
  for (const char* req : {"name", "num_allied_units", "num_enemy_units", "groups", "attack_point",
                          "ally_has_shields", "enemy_has_shields", "num_unit_types"})
    if (!j.contains(req)) fail(path, req, "missing");
  if (j.contains("terrain") == j.contains("terrain_preset"))
    fail(path, "terrain", "give exactly one of \"terrain\" and \"terrain_preset\"");
  for (auto it = j.begin(); it != j.end(); ++it) {
    static const char* known[] = {"name", "num_allied_units", "num_enemy_units", "groups", "attack_point",
                                  "terrain", "terrain_preset", "ally_has_shields", "enemy_has_shields",
                                  "width", "height", "num_unit_types", "unit_type_ids", "custom_unit_path"};
    if (std::none_of(std::begin(known), std::end(known), [&](const char* k) { return it.key() == k; }))
      fail(path, it.key(), "unknown field");
  }
  MapInfo m;
  m.name = string(j.at("name"), path, "name");
  m.num_allied_units = integer(j.at("num_allied_units"), path, "num_allied_units");
  m.num_enemy_units = integer(j.at("num_enemy_units"), path, "num_enemy_units");
  if (m.num_allied_units < 1) fail(path, "num_allied_units", "must be at least 1, got " + show(j.at("num_allied_units")));
  if (m.num_enemy_units < 1) fail(path, "num_enemy_units", "must be at least 1, got " + show(j.at("num_enemy_units")));
  m.ally_has_shields = boolean(j.at("ally_has_shields"), path, "ally_has_shields");
  m.enemy_has_shields = boolean(j.at("enemy_has_shields"), path, "enemy_has_shields");
  if (j.contains("width")) m.width = integer(j.at("width"), path, "width");
  if (j.contains("height")) m.height = integer(j.at("height"), path, "height");
  if (m.width < 1 || m.width > 4096) fail(path, "width", "out of range: " + std::to_string(m.width));
  if (m.height < 1 || m.height > 4096) fail(path, "height", "out of range: " + std::to_string(m.height));
  const json& ap = j.at("attack_point");
  if (!ap.is_array() || ap.size() != 2) fail(path, "attack_point", "expected [x, y], got " + show(ap));
  m.attack_x = number(ap[0], path, "attack_point[0]");
  m.attack_y = number(ap[1], path, "attack_point[1]");

  // Terrain: a preset's .slt file (rows reversed), or rows given inline
  // (upstream takes them as they are, row 0 first).
  if (j.contains("terrain_preset")) {
    m.terrain_preset = string(j.at("terrain_preset"), path, "terrain_preset");
    const auto& presets = terrain_preset_names();
    if (std::find(presets.begin(), presets.end(), m.terrain_preset) == presets.end())
      fail(path, "terrain_preset", "unknown preset " + show(j.at("terrain_preset")) +
                                       " (SIMPLE, CHECKERBOARD, NARROW, RAVINE, OCTAGON, CORRIDOR, PENTAGON or ALL_GREEN)");
    const std::string rel = "smaclite/terrain/" + lower(m.terrain_preset) + ".slt";
    m.terrain = parse_terrain(read_model_file(rel), models_dir() + "/" + rel);
  } else {
    const json& t = j.at("terrain");
    if (!t.is_array() || t.empty()) fail(path, "terrain", "expected a non-empty list of rows");
    for (std::size_t r = 0; r < t.size(); ++r) {
      const std::string field = "terrain[" + std::to_string(r) + "]";
      std::vector<Terrain> row;
      auto cell = [&](const std::string& s, std::size_t c) {
        if (s == "_") return Terrain::kNormal;
        if (s == "C") return Terrain::kCliff;
        if (s == "X") return Terrain::kNone;
        fail(path, field + "[" + std::to_string(c) + "]", "unknown terrain \"" + s + "\" (\"_\", \"C\" or \"X\")");
      };
      if (t[r].is_string()) {
        const std::string s = t[r].get<std::string>();
        for (std::size_t c = 0; c < s.size(); ++c) row.push_back(cell(std::string(1, s[c]), c));
      } else if (t[r].is_array()) {
        for (std::size_t c = 0; c < t[r].size(); ++c) row.push_back(cell(string(t[r][c], path, field), c));
      } else {
        fail(path, field, "expected a string or a list, got " + show(t[r]));
      }
      if (row.empty() || (!m.terrain.empty() && row.size() != m.terrain.front().size()))
        fail(path, field, "has " + std::to_string(row.size()) + " cells" +
                              (m.terrain.empty() ? "" : ", the first row " + std::to_string(m.terrain.front().size())));
      m.terrain.push_back(std::move(row));
    }
  }
  // upstream's __can_move reads terrain[int(y)][int(x)] for 0 <= y < width,
  // 0 <= x < height; a smaller terrain would raise there.
  if (static_cast<int>(m.terrain.size()) < m.width || static_cast<int>(m.terrain.front().size()) < m.height)
    fail(path, "terrain", std::to_string(m.terrain.size()) + " rows of " + std::to_string(m.terrain.front().size()) +
                              " cells, smaller than the map (" + std::to_string(m.width) + " by " +
                              std::to_string(m.height) + ")");

  // Groups and their unit types.
  const std::string custom_dir = [&] {
    if (!j.contains("custom_unit_path")) return map_dir;
    const std::filesystem::path p(string(j.at("custom_unit_path"), path, "custom_unit_path"));
    return (p.is_absolute() ? p : std::filesystem::path(map_dir) / p).string();
  }();
  auto type_index = [&](const std::string& key, const std::string& field) {
    for (std::size_t i = 0; i < m.types.size(); ++i)
      if (m.types[i].key == key) return static_cast<int>(i);
    const auto& standard = standard_unit_names();
    if (std::find(standard.begin(), standard.end(), key) != standard.end()) {
      const std::string rel = "smaclite/units/" + lower(key) + ".json";
      m.types.push_back(parse_unit_type(read_model_file(rel), models_dir() + "/" + rel, key));
    } else {
      std::filesystem::path f(key);
      if (!f.is_absolute()) f = std::filesystem::path(custom_dir) / f;
      if (f.extension() != ".json") f += ".json";
      if (!std::filesystem::exists(f))
        fail(path, field, "unknown unit " + show(json(key)) + ": not a standard unit and no file " + f.string());
      m.types.push_back(parse_unit_type(read_file(f.string()), f.string(), key));
    }
    return static_cast<int>(m.types.size() - 1);
  };
  const json& groups = j.at("groups");
  if (!groups.is_array() || groups.empty()) fail(path, "groups", "expected a non-empty list, got " + show(groups));
  int allies = 0, enemies = 0;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const std::string gf = "groups[" + std::to_string(g) + "]";
    const json& gj = groups[g];
    if (!gj.is_object()) fail(path, gf, "expected an object, got " + show(gj));
    for (const char* req : {"x", "y", "faction", "units"})
      if (!gj.contains(req)) fail(path, gf + "." + req, "missing");
    for (auto it = gj.begin(); it != gj.end(); ++it)
      if (it.key() != "x" && it.key() != "y" && it.key() != "faction" && it.key() != "units")
        fail(path, gf + "." + it.key(), "unknown field");
    Group grp;
    grp.x = number(gj.at("x"), path, gf + ".x");
    grp.y = number(gj.at("y"), path, gf + ".y");
    const std::string fac = string(gj.at("faction"), path, gf + ".faction");
    if (fac == "ALLY") grp.faction = Faction::kAlly;
    else if (fac == "ENEMY") grp.faction = Faction::kEnemy;
    else fail(path, gf + ".faction", "unknown faction " + show(gj.at("faction")) + " (ALLY or ENEMY)");
    const json& units = gj.at("units");
    if (!units.is_object() || units.empty()) fail(path, gf + ".units", "expected an object of unit: count, got " + show(units));
    m.groups.push_back(std::move(grp));
  }
  // The units of a group in the file's order (it decides placement and ids;
  // nlohmann::json sorts keys, ordered_json keeps them).
  const nlohmann::ordered_json oj = nlohmann::ordered_json::parse(text);
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const std::string gf = "groups[" + std::to_string(g) + "]";
    const auto& units = oj.at("groups")[g].at("units");
    for (auto it = units.begin(); it != units.end(); ++it) {
      const std::string uf = gf + ".units." + it.key();
      const int count = integer(json(it.value()), path, uf);
      if (count < 0) fail(path, uf, "must not be negative, got " + std::to_string(count));
      const int ti = type_index(it.key(), uf);
      m.groups[g].units.emplace_back(ti, count);
      (m.groups[g].faction == Faction::kAlly ? allies : enemies) += count;
    }
  }
  if (allies != m.num_allied_units)
    fail(path, "num_allied_units", std::to_string(m.num_allied_units) + ", but the ALLY groups have " + std::to_string(allies) + " units");
  if (enemies != m.num_enemy_units)
    fail(path, "num_enemy_units", std::to_string(m.num_enemy_units) + ", but the ENEMY groups have " + std::to_string(enemies) + " units");

  m.num_unit_types = integer(j.at("num_unit_types"), path, "num_unit_types");
  if (m.num_unit_types < 0) fail(path, "num_unit_types", "must not be negative, got " + std::to_string(m.num_unit_types));
  if (m.num_unit_types == 1) m.num_unit_types = 0;
  m.unit_type_ids.assign(m.types.size(), -1);
  if (j.contains("unit_type_ids")) {
    const json& ids = j.at("unit_type_ids");
    if (!ids.is_object()) fail(path, "unit_type_ids", "expected an object of unit: index, got " + show(ids));
    for (auto it = ids.begin(); it != ids.end(); ++it) {
      const std::string f = "unit_type_ids." + it.key();
      const int id = integer(it.value(), path, f);
      if (id < 0 || (m.num_unit_types > 0 && id >= m.num_unit_types))
        fail(path, f, "index " + std::to_string(id) + " outside 0.." + std::to_string(m.num_unit_types - 1));
      for (std::size_t i = 0; i < m.types.size(); ++i)
        if (m.types[i].key == it.key()) m.unit_type_ids[i] = id;
    }
  }
  if (m.num_unit_types > 0)
    for (std::size_t i = 0; i < m.types.size(); ++i)
      if (m.unit_type_ids[i] < 0) fail(path, "unit_type_ids", "has no index for unit " + m.types[i].key);
  return m;
}

std::vector<std::string> shipped_maps() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(models_dir() + "/smaclite/maps", ec))
    if (e.path().extension() == ".json") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::string shipped_map_name(const std::string& name) {
  for (const auto& n : shipped_maps())
    if (lower(n) == lower(name)) return n;
  return "";
}

MapInfo load_map(const std::string& name) {
  const std::string stem = shipped_map_name(name);
  if (!stem.empty()) {
    const std::string rel = "smaclite/maps/" + stem + ".json";
    return parse_map(read_model_file(rel), models_dir() + "/" + rel, models_dir() + "/smaclite/maps");
  }
  std::string list;
  for (const auto& n : shipped_maps()) list += (list.empty() ? "" : ", ") + n;
  throw Error("smaclite: unknown map \"" + name + "\" (maps: " + list + "; or give map_file=PATH)");
}

MapInfo load_map_file(const std::string& path) {
  return parse_map(read_file(path), path, std::filesystem::path(path).parent_path().string());
}

int smac_time_limit(const std::string& map_name) {
  static const std::map<std::string, int> limits{
      {"3m", 60},          {"8m", 120},        {"25m", 150},           {"5m_vs_6m", 70},   {"8m_vs_9m", 120},
      {"10m_vs_11m", 150}, {"27m_vs_30m", 180}, {"mmm", 150},           {"mmm2", 180},      {"2s3z", 120},
      {"3s5z", 150},       {"3s5z_vs_3s6z", 170}, {"3s_vs_3z", 150},    {"3s_vs_4z", 200},  {"3s_vs_5z", 250},
      {"1c3s5z", 180},     {"2m_vs_1z", 150},  {"corridor", 400},      {"6h_vs_8z", 150},  {"2s_vs_1sc", 300},
      {"so_many_baneling", 100}, {"bane_vs_bane", 200}, {"2c_vs_64zg", 400}};
  const auto it = limits.find(lower(map_name));
  return it == limits.end() ? 0 : it->second;
}

}  // namespace seac::sim::smaclite
