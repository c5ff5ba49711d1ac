// NpRandom (sim/smaclite/np_random.*) against numpy 1.24.2's own
// Generator(PCG64(SeedSequence(seed))) (tests/data/smaclite-lib/np_random.json,
// written by scripts/gen_smaclite_lib_data.py): states after seeding, raw
// 64-bit outputs, mixed 32/64-bit draws, random_interval, Generator.shuffle
// on lists; the state JSON round trip and its errors.
#include <catch2/catch.hpp>

#include <cctype>
#include <cstdint>
#include <fstream>
#include <numeric>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/env.h"
#include "sim/smaclite/np_random.h"

namespace {

using nlohmann::json;
using seac::sim::Error;
using seac::sim::smaclite::NpRandom;
using seac::sim::smaclite::NpRandomState;

const json& data() {
  static const json d = [] {
    std::ifstream in(std::string(SEAC_TEST_DATA) + "/smaclite-lib/np_random.json");
    REQUIRE(in.good());
    return json::parse(in);
  }();
  return d;
}

std::string case_name(const json& c) { return "seed " + c.at("seed").dump(); }

// Runs `ops` ("3" next32, "6" next64, "4" interval(10^6)) like the generator script.
std::vector<std::uint64_t> run_ops(NpRandom& g, const std::string& ops) {
  std::vector<std::uint64_t> out;
  for (const char op : ops) out.push_back(op == '3' ? g.next32() : op == '6' ? g.next64() : g.interval(1000000));
  return out;
}

}  // namespace

TEST_CASE("NpRandom: numpy's states and draws for every seed", "[smaclite][np_random]") {
  REQUIRE(data().at("numpy") == "1.24.2");
  const json& cases = data().at("cases");
  REQUIRE(cases.size() >= 10);
  for (const json& c : cases) {
    INFO(case_name(c));
    const auto seed = c.at("seed").get<std::uint64_t>();

    NpRandom g(seed);
    CHECK(g.to_json() == c.at("state"));
    for (const json& v : c.at("next64")) CHECK(g.next64() == v.get<std::uint64_t>());
    CHECK(g.to_json() == c.at("state_after_next64"));

    g.seed(seed);  // reseeding an used generator is a fresh one
    CHECK(g.to_json() == c.at("state"));
    const json& mixed = c.at("mixed");
    const auto values = run_ops(g, mixed.at("ops").get<std::string>());
    CHECK(json(values) == mixed.at("values"));
    CHECK(g.to_json() == mixed.at("state_after"));

    g.seed(seed);
    for (const json& draw : c.at("interval").at("draws")) {
      const auto max = draw.at(0).get<std::uint64_t>();
      for (const json& v : draw.at(1)) {
        INFO("interval(" << max << ")");
        CHECK(g.interval(max) == v.get<std::uint64_t>());
      }
    }
    CHECK(g.to_json() == c.at("interval").at("state_after"));

    g.seed(seed);
    for (const json& expected : c.at("shuffles").at("lists")) {
      std::vector<int> x(expected.size());
      std::iota(x.begin(), x.end(), 0);
      g.shuffle(x.data(), x.size());
      INFO("shuffle of " << x.size());
      CHECK(json(x) == expected);
    }
    CHECK(g.to_json() == c.at("shuffles").at("state_after"));
  }
}

TEST_CASE("NpRandom: shuffle moves any type the same way", "[smaclite][np_random]") {
  NpRandom a(7), b(7);
  std::vector<int> ints(23);
  std::iota(ints.begin(), ints.end(), 0);
  std::vector<std::string> strings;
  for (const int i : ints) strings.push_back("unit" + std::to_string(i));
  a.shuffle(ints.data(), ints.size());
  b.shuffle(strings.data(), strings.size());
  for (std::size_t i = 0; i < ints.size(); ++i) CHECK(strings[i] == "unit" + std::to_string(ints[i]));
  CHECK(a == b);
  // Lists of 0 and 1 elements draw nothing (numpy's range(1, n) is empty).
  const NpRandomState before = a.state();
  a.shuffle(ints.data(), 0);
  a.shuffle(ints.data(), 1);
  CHECK(a.state() == before);
}

TEST_CASE("NpRandom: state JSON round trip, buffered half included", "[smaclite][np_random]") {
  NpRandom g(2024);
  g.next64();
  g.next32();  // leaves the high half buffered
  const json j = g.to_json();
  CHECK(j.at("has_uint32") == 1);
  CHECK(j.at("bit_generator") == "PCG64");
  CHECK(j.at("state").at("state").get<std::string>().rfind("0x", 0) == 0);

  NpRandom h(1);
  h.from_json(j);
  CHECK(h == g);
  CHECK(h.to_json() == j);
  for (int i = 0; i < 9; ++i) {
    CHECK(h.next32() == g.next32());
    CHECK(h.interval(77) == g.interval(77));
    CHECK(h.next64() == g.next64());
  }

  // set_state / state() carry the same words.
  NpRandom k;
  k.set_state(g.state());
  CHECK(k == g);
  CHECK(k.next64() == g.next64());

  // Upper-case digits and leading zeros read back to the same numbers.
  json loose = g.to_json();
  const std::string s = loose["state"]["state"].get<std::string>();
  std::string upper = "0X000";
  for (std::size_t i = 2; i < s.size(); ++i) upper += static_cast<char>(std::toupper(static_cast<unsigned char>(s[i])));
  loose["state"]["state"] = upper;
  NpRandom m;
  m.from_json(loose);
  CHECK(m == g);

  // The largest values fit.
  json big = g.to_json();
  big["state"]["state"] = "0xffffffffffffffffffffffffffffffff";
  big["state"]["inc"] = "0x0";
  m.from_json(big);
  CHECK(m.state().state_high == ~std::uint64_t{0});
  CHECK(m.state().state_low == ~std::uint64_t{0});
  CHECK(m.state().inc_high == 0);
  CHECK(m.to_json()["state"]["inc"] == "0x0");
}

TEST_CASE("NpRandom: malformed state JSON names the field and the value", "[smaclite][np_random]") {
  const NpRandom original(99);
  const json good = original.to_json();
  struct Bad {
    std::string field;   // what the message must name
    std::string shown;   // and the value it must show
    json value;
  };
  const auto with = [&good](const std::string& outer, const std::string& inner, const json& v) {
    json j = good;
    if (inner.empty()) {
      j[outer] = v;
    } else {
      j[outer][inner] = v;
    }
    return j;
  };
  const std::vector<Bad> bads = {
      {"state.state", "\"12345\"", with("state", "state", "12345")},
      {"state.state", "\"0x\"", with("state", "state", "0x")},
      {"state.state", "\"0xfg\"", with("state", "state", "0xfg")},
      {"state.state", "\" 0x1\"", with("state", "state", " 0x1")},
      {"state.state", "\"0x100000000000000000000000000000000\"",
       with("state", "state", "0x100000000000000000000000000000000")},
      {"state.state", "12345", with("state", "state", 12345)},
      {"state.inc", "\"-0x5\"", with("state", "inc", "-0x5")},
      {"state.inc", "null", with("state", "inc", nullptr)},
      {"has_uint32", "2", with("has_uint32", "", 2)},
      {"has_uint32", "true", with("has_uint32", "", true)},
      {"uinteger", "4294967296", with("uinteger", "", 4294967296ULL)},
      {"uinteger", "-1", with("uinteger", "", -1)},
      {"uinteger", "\"7\"", with("uinteger", "", "7")},
      {"bit_generator", "\"MT19937\"", with("bit_generator", "", "MT19937")},
      {"state", "[1,2]", with("state", "", json::array({1, 2}))},
  };
  for (const Bad& bad : bads) {
    INFO(bad.value.dump());
    NpRandom g(99);
    try {
      g.from_json(bad.value);
      FAIL("accepted");
    } catch (const Error& e) {
      const std::string what = e.what();
      CHECK(what.find("\"" + bad.field + "\"") != std::string::npos);
      CHECK(what.find(bad.shown) != std::string::npos);
      CHECK(what.find('\n') == std::string::npos);
    }
    CHECK(g == original);  // unchanged
  }
  // Missing fields and a non-object.
  for (const char* key : {"bit_generator", "state", "has_uint32", "uinteger"}) {
    json j = good;
    j.erase(key);
    NpRandom g(99);
    try {
      g.from_json(j);
      FAIL("accepted a state without " << key);
    } catch (const Error& e) {
      CHECK(std::string(e.what()).find(std::string("missing \"") + key + "\"") != std::string::npos);
    }
  }
  json no_inc = good;
  no_inc["state"].erase("inc");
  NpRandom g(99);
  CHECK_THROWS_WITH(g.from_json(no_inc), Catch::Contains("missing \"state.inc\""));
  CHECK_THROWS_AS(g.from_json(json::array()), Error);
  CHECK(g == original);
}
