// numpy's default generator as SMAClite gets it from gymnasium
// (`seeding.np_random(seed)`): np.random.Generator(np.random.PCG64(
// np.random.SeedSequence(seed))), numpy 1.24, bit for bit.
//
// - Seeding: SeedSequence(seed) splits the non-negative integer into 32-bit
//   words (lowest first; 0 is one word), hashes them into a pool of four
//   words, and generate_state(4, uint64) draws the PCG64 seed and stream
//   (initstate = words[0]:words[1], initseq = words[2]:words[3], high:low).
// - PCG64 is the 128-bit LCG with XSL-RR output: next64() steps, then
//   outputs rotr64(high ^ low, high >> 58) of the new state.
// - next32() is numpy's buffered half: one next64() serves two calls, the
//   low 32 bits first, the high 32 bits kept in `uinteger` (has_uint32).
// - interval(max) is numpy's random_interval: a uniform integer in [0, max]
//   by mask rejection, drawing next32() while max fits in 32 bits and
//   next64() otherwise.
// - shuffle() is Generator.shuffle on a Python list (numpy's untyped path:
//   for i from n-1 down to 1, j = random_interval(i), swap x[i] and x[j]).
//   A 1-d ndarray takes numpy's buffer path, which draws the same j's too.
//
// State: upstream's `bit_generator.state` dict, {"bit_generator": "PCG64",
// "state": {"state": S, "inc": I}, "has_uint32": 0|1, "uinteger": U}, with
// the 128-bit S and I written as hex strings "0x...".
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>

#include <nlohmann/json_fwd.hpp>

namespace seac::sim::smaclite {

// The words of upstream's state dict; the 128-bit numbers split high:low.
struct NpRandomState {
  std::uint64_t state_high = 0, state_low = 0;  // state['state']['state']
  std::uint64_t inc_high = 0, inc_low = 0;      // state['state']['inc']
  int has_uint32 = 0;                           // 0 or 1
  std::uint32_t uinteger = 0;                   // the buffered high half of the last next64
  bool operator==(const NpRandomState& o) const {
    return state_high == o.state_high && state_low == o.state_low && inc_high == o.inc_high &&
           inc_low == o.inc_low && has_uint32 == o.has_uint32 && uinteger == o.uinteger;
  }
  bool operator!=(const NpRandomState& o) const { return !(*this == o); }
};

class NpRandom {
 public:
  explicit NpRandom(std::uint64_t seed = 0) { this->seed(seed); }

  // As Generator(PCG64(SeedSequence(seed))): has_uint32 and uinteger cleared.
  void seed(std::uint64_t seed);

  // PCG64's next 64-bit output (numpy's next_uint64).
  std::uint64_t next64() {
    state_ = state_ * kMultiplier + inc_;
    const auto high = static_cast<std::uint64_t>(state_ >> 64);
    const auto low = static_cast<std::uint64_t>(state_);
    const unsigned rot = static_cast<unsigned>(high >> 58);
    const std::uint64_t x = high ^ low;
    return (x >> rot) | (x << ((64 - rot) & 63));
  }

  // numpy's next_uint32: the low half of a fresh next64(), then its high half.
  std::uint32_t next32() {
    if (has_uint32_) {
      has_uint32_ = 0;
      return uinteger_;
    }
    const std::uint64_t next = next64();
    has_uint32_ = 1;
    uinteger_ = static_cast<std::uint32_t>(next >> 32);
    return static_cast<std::uint32_t>(next);
  }

  // numpy's random_interval: uniform in [0, max] (0 draws nothing).
  std::uint64_t interval(std::uint64_t max) {
    if (max == 0) return 0;
    std::uint64_t mask = max;
    mask |= mask >> 1;
    mask |= mask >> 2;
    mask |= mask >> 4;
    mask |= mask >> 8;
    mask |= mask >> 16;
    mask |= mask >> 32;
    std::uint64_t value;
    if (max <= 0xffffffffULL) {
      do value = next32() & mask; while (value > max);
    } else {
      do value = next64() & mask; while (value > max);
    }
    return value;
  }

  // Generator.shuffle(list) on [first, first + n).
  template <class T>
  void shuffle(T* first, std::size_t n) {
    if (n < 2) return;
    for (std::size_t i = n - 1; i >= 1; --i) {
      const auto j = static_cast<std::size_t>(interval(i));
      using std::swap;
      swap(first[i], first[j]);
    }
  }

  NpRandomState state() const;
  void set_state(const NpRandomState& s);

  // Upstream's state dict (header comment). from_json reads the same form and
  // throws seac::sim::Error naming the field and its value on anything else
  // (the generator is unchanged then).
  nlohmann::json to_json() const;
  void from_json(const nlohmann::json& j);

  bool operator==(const NpRandom& o) const { return state() == o.state(); }
  bool operator!=(const NpRandom& o) const { return !(*this == o); }

 private:
  __extension__ using u128 = unsigned __int128;
  // PCG's default 128-bit multiplier, 2549297995355413924 * 2^64 + 4865540595714422341.
  static constexpr u128 kMultiplier = (static_cast<u128>(0x2360ed051fc65da4ULL) << 64) | 0x4385df649fccf645ULL;

  u128 state_ = 0;
  u128 inc_ = 0;
  int has_uint32_ = 0;
  std::uint32_t uinteger_ = 0;
};

}  // namespace seac::sim::smaclite
