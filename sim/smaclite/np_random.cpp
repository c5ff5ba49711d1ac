#include "sim/smaclite/np_random.h"

#include <array>
#include <string>

#include <nlohmann/json.hpp>

#include "sim/env.h"
#include "sim/json_int.h"

namespace seac::sim::smaclite {

namespace {

using nlohmann::json;

// SeedSequence's hash constants (numpy/random/bit_generator.pyx).
constexpr std::uint32_t kInitA = 0x43b0d7e5;
constexpr std::uint32_t kMultA = 0x931e8875;
constexpr std::uint32_t kInitB = 0x8b51f9dd;
constexpr std::uint32_t kMultB = 0x58f38ded;
constexpr std::uint32_t kMixMultL = 0xca01f9dd;
constexpr std::uint32_t kMixMultR = 0x4973f715;
constexpr unsigned kXShift = 16;  // half the bits of a uint32
constexpr std::size_t kPoolSize = 4;

std::uint32_t hashmix(std::uint32_t value, std::uint32_t& hash_const) {
  value ^= hash_const;
  hash_const *= kMultA;
  value *= hash_const;
  value ^= value >> kXShift;
  return value;
}

std::uint32_t mix(std::uint32_t x, std::uint32_t y) {
  std::uint32_t result = kMixMultL * x - kMixMultR * y;
  result ^= result >> kXShift;
  return result;
}

// SeedSequence(entropy).pool for entropy given as its uint32 words (no spawn key).
std::array<std::uint32_t, kPoolSize> mix_entropy(const std::uint32_t* entropy, std::size_t n) {
  std::array<std::uint32_t, kPoolSize> pool{};
  std::uint32_t hash_const = kInitA;
  for (std::size_t i = 0; i < kPoolSize; ++i) pool[i] = hashmix(i < n ? entropy[i] : 0, hash_const);
  for (std::size_t src = 0; src < kPoolSize; ++src)
    for (std::size_t dst = 0; dst < kPoolSize; ++dst)
      if (src != dst) pool[dst] = mix(pool[dst], hashmix(pool[src], hash_const));
  for (std::size_t src = kPoolSize; src < n; ++src)
    for (std::size_t dst = 0; dst < kPoolSize; ++dst) pool[dst] = mix(pool[dst], hashmix(entropy[src], hash_const));
  return pool;
}

// generate_state(n_words, np.uint64): 2 * n_words uint32 words cycling over
// the pool, paired little-endian into uint64 words.
template <std::size_t N>
std::array<std::uint64_t, N> generate_state(const std::array<std::uint32_t, kPoolSize>& pool) {
  std::array<std::uint32_t, 2 * N> words{};
  std::uint32_t hash_const = kInitB;
  for (std::size_t i = 0; i < words.size(); ++i) {
    std::uint32_t v = pool[i % kPoolSize];
    v ^= hash_const;
    hash_const *= kMultB;
    v *= hash_const;
    v ^= v >> kXShift;
    words[i] = v;
  }
  std::array<std::uint64_t, N> out{};
  for (std::size_t k = 0; k < N; ++k) out[k] = words[2 * k] | (static_cast<std::uint64_t>(words[2 * k + 1]) << 32);
  return out;
}

std::string hex128(std::uint64_t high, std::uint64_t low) {
  static const char* const kDigits = "0123456789abcdef";
  std::string digits;
  for (int shift = 60; shift >= 0; shift -= 4) digits += kDigits[(high >> shift) & 15];
  for (int shift = 60; shift >= 0; shift -= 4) digits += kDigits[(low >> shift) & 15];
  const auto first = digits.find_first_not_of('0');
  return "0x" + (first == std::string::npos ? std::string("0") : digits.substr(first));
}

std::string shown(const json& v) {
  std::string s = v.dump();
  if (s.size() > 80) s = s.substr(0, 77) + "...";
  return s;
}

[[noreturn]] void bad_field(const std::string& field, const std::string& what, const json& v) {
  throw Error("NpRandom state: \"" + field + "\" " + what + ": " + shown(v));
}

const json& field(const json& obj, const char* key, const std::string& name) {
  const auto it = obj.find(key);
  if (it == obj.end()) throw Error("NpRandom state: missing \"" + name + "\" in " + shown(obj));
  return *it;
}

// "0x" and 1 to 32 significant hex digits (leading zeros allowed): [0, 2^128).
void parse_hex128(const json& v, const std::string& name, std::uint64_t& high, std::uint64_t& low) {
  const char* const what = "is not a hex string \"0x...\" below 2^128";
  if (!v.is_string()) bad_field(name, what, v);
  const auto& s = v.get_ref<const std::string&>();
  if (s.size() < 3 || s[0] != '0' || (s[1] != 'x' && s[1] != 'X')) bad_field(name, what, v);
  high = 0;
  low = 0;
  for (std::size_t i = 2; i < s.size(); ++i) {
    const char c = s[i];
    unsigned d;
    if (c >= '0' && c <= '9') {
      d = static_cast<unsigned>(c - '0');
    } else if (c >= 'a' && c <= 'f') {
      d = static_cast<unsigned>(c - 'a' + 10);
    } else if (c >= 'A' && c <= 'F') {
      d = static_cast<unsigned>(c - 'A' + 10);
    } else {
      bad_field(name, what, v);
    }
    if (high >> 60) bad_field(name, what, v);
    high = (high << 4) | (low >> 60);
    low = (low << 4) | d;
  }
}

}  // namespace

void NpRandom::seed(std::uint64_t seed) {
  // SeedSequence's _int_to_uint32_array: lowest word first, 0 is [0].
  std::uint32_t entropy[2] = {static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32)};
  const std::size_t n = (seed >> 32) != 0 ? 2 : 1;
  const auto words = generate_state<4>(mix_entropy(entropy, n));
  const u128 initstate = (static_cast<u128>(words[0]) << 64) | words[1];
  const u128 initseq = (static_cast<u128>(words[2]) << 64) | words[3];
  // pcg_setseq_128_srandom_r
  state_ = 0;
  inc_ = (initseq << 1) | 1;
  state_ = state_ * kMultiplier + inc_;
  state_ += initstate;
  state_ = state_ * kMultiplier + inc_;
  has_uint32_ = 0;
  uinteger_ = 0;
}

NpRandomState NpRandom::state() const {
  NpRandomState s;
  s.state_high = static_cast<std::uint64_t>(state_ >> 64);
  s.state_low = static_cast<std::uint64_t>(state_);
  s.inc_high = static_cast<std::uint64_t>(inc_ >> 64);
  s.inc_low = static_cast<std::uint64_t>(inc_);
  s.has_uint32 = has_uint32_;
  s.uinteger = uinteger_;
  return s;
}

void NpRandom::set_state(const NpRandomState& s) {
  state_ = (static_cast<u128>(s.state_high) << 64) | s.state_low;
  inc_ = (static_cast<u128>(s.inc_high) << 64) | s.inc_low;
  has_uint32_ = s.has_uint32 != 0 ? 1 : 0;
  uinteger_ = s.uinteger;
}

json NpRandom::to_json() const {
  const NpRandomState s = state();
  return json{{"bit_generator", "PCG64"},
              {"state", {{"state", hex128(s.state_high, s.state_low)}, {"inc", hex128(s.inc_high, s.inc_low)}}},
              {"has_uint32", s.has_uint32},
              {"uinteger", s.uinteger}};
}

void NpRandom::from_json(const json& j) {
  if (!j.is_object()) throw Error("NpRandom state: not an object: " + shown(j));
  const json& gen = field(j, "bit_generator", "bit_generator");
  if (!gen.is_string() || gen.get_ref<const std::string&>() != "PCG64")
    bad_field("bit_generator", "is not \"PCG64\"", gen);
  const json& inner = field(j, "state", "state");
  if (!inner.is_object()) bad_field("state", "is not an object", inner);
  NpRandomState s;
  parse_hex128(field(inner, "state", "state.state"), "state.state", s.state_high, s.state_low);
  parse_hex128(field(inner, "inc", "state.inc"), "state.inc", s.inc_high, s.inc_low);
  const json& has = field(j, "has_uint32", "has_uint32");
  const auto has_v = json_integer<int>(has);
  if (!has_v || (*has_v != 0 && *has_v != 1)) bad_field("has_uint32", "is not 0 or 1", has);
  s.has_uint32 = *has_v;
  const json& uint = field(j, "uinteger", "uinteger");
  const auto uint_v = json_integer<std::uint32_t>(uint);
  if (!uint_v) bad_field("uinteger", "is not an integer in [0, 2^32)", uint);
  s.uinteger = *uint_v;
  set_state(s);
}

}  // namespace seac::sim::smaclite
