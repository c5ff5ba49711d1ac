// SMAClite's data: unit types, maps and terrain, read from files in
// SMAClite's own formats (models/smaclite/README.md describes every field).
//
// Unit types are upstream's `UnitStats` (unit_type.py), maps its `MapInfo`
// (maps/map.py), terrain its `.slt` text (terrain/terrain.py). A malformed
// file throws Error naming the file, the field and the value, in one line.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace seac::sim::smaclite {

enum class Plane : std::uint8_t { kGround = 0, kAir = 1, kColossus = 2 };
constexpr int kPlanes = 3;
enum class Faction : std::uint8_t { kAlly, kEnemy };
enum class CombatType : std::uint8_t { kDamage, kHealing };
enum class TargeterKind : std::uint8_t { kStandard, kKamikaze, kLaserBeam, kHeal };
// Attributes, upstream's order (unit_type.py Attribute).
enum class Attribute : std::uint8_t { kLight, kArmored, kMassive, kBiological, kMechanical, kPsionic, kStructure, kHeroic };

const char* plane_name(Plane p);
const char* combat_type_name(CombatType c);

struct UnitType {
  std::string key;   // as the map names it: "MARINE", or a custom file name
  std::string name;  // upstream's stats.name: the file's stem ("marine")
  double hp = 0, armor = 0, damage = 0, cooldown = 0, speed = 0, attack_range = 0, size = 0;
  std::uint32_t attributes = 0;     // bit per Attribute
  std::uint8_t valid_targets = 0;   // bit per Plane
  double shield = 0, energy = 0, starting_energy = 0;
  int attacks = 1;
  CombatType combat_type = CombatType::kDamage;
  double minimum_scan_range = 5;
  std::vector<std::pair<Attribute, double>> bonuses;  // in the file's order
  Plane plane = Plane::kGround;
  double hp_regen = 0;
  TargeterKind targeter = TargeterKind::kStandard;
  double kamikaze_radius = 0;              // KAMIKAZE: radius
  double beam_width = 0, beam_height = 0;  // LASER_BEAM: width, height

  double radius() const { return size / 2; }
  bool targets(Plane p) const { return (valid_targets >> static_cast<int>(p)) & 1U; }
  bool has(Attribute a) const { return (attributes >> static_cast<int>(a)) & 1U; }
};

enum class Terrain : std::uint8_t { kNormal, kCliff, kNone };  // '_', 'C', 'X'

struct Group {
  double x = 0, y = 0;
  Faction faction = Faction::kAlly;
  std::vector<std::pair<int, int>> units;  // (index into MapInfo::types, count), the file's order
};

struct MapInfo {
  std::string name;
  int num_allied_units = 0, num_enemy_units = 0;
  std::vector<Group> groups;
  double attack_x = 0, attack_y = 0;
  // terrain[y][x], y = 0 the bottom row (an .slt file's last line).
  std::vector<std::vector<Terrain>> terrain;
  std::string terrain_preset;  // "" for an inline terrain
  bool ally_has_shields = false, enemy_has_shields = false;
  int width = 32, height = 32;
  int num_unit_types = 0;            // 0 for single-type maps (upstream turns 1 into 0)
  std::vector<UnitType> types;       // every type the groups use, first use first
  std::vector<int> unit_type_ids;    // per type: its one-hot index (num_unit_types > 0)
};

// Upstream's standard unit names (the enum StandardUnit) and terrain presets.
const std::vector<std::string>& standard_unit_names();
const std::vector<std::string>& terrain_preset_names();
// The maps shipped in models/smaclite/maps (file stems, sorted).
std::vector<std::string> shipped_maps();
// The shipped map whose name equals `name` ignoring case ("MMM" -> "mmm"),
// or "" if there is none.
std::string shipped_map_name(const std::string& name);

// Parses a unit file's JSON text; `path` names it in errors, `key` is the
// name the map used.
UnitType parse_unit_type(const std::string& text, const std::string& path, const std::string& key);
// Parses an .slt terrain text (rows top line first, as upstream's files).
std::vector<std::vector<Terrain>> parse_terrain(const std::string& text, const std::string& path);
// Parses a map file's JSON text. Standard units and terrain presets are
// read from models/smaclite; custom units from `custom_unit_path`, relative
// to the map file's folder `map_dir`.
MapInfo parse_map(const std::string& text, const std::string& path, const std::string& map_dir);
// A shipped map by name ("3m"), or a map file by path.
MapInfo load_map(const std::string& name);
MapInfo load_map_file(const std::string& path);

// SMAC's episode limit for a map name (oxwhirl/smac smac_maps.py), 0 if SMAC
// has no such map.
int smac_time_limit(const std::string& map_name);

}  // namespace seac::sim::smaclite
