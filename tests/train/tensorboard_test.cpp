#include <catch2/catch.hpp>

#include <cstring>
#include <vector>
#include <fstream>
#include <stdexcept>

#include "tests/train/test_util.h"
#include "train/crc32c.h"
#include "train/tensorboard.h"

using namespace seac::train;

TEST_CASE("crc32c matches the standard check values", "[train][tensorboard]") {
  CHECK(crc32c("123456789", 9) == 0xe3069283u);
  CHECK(crc32c("", 0) == 0u);
  // RFC 3720 B.4: 32 bytes of zeros and of 0xff.
  unsigned char zeros[32] = {0};
  unsigned char ones[32];
  std::memset(ones, 0xff, sizeof ones);
  CHECK(crc32c(zeros, 32) == 0x8a9136aau);
  CHECK(crc32c(ones, 32) == 0x62a8ab43u);
  // Continuing a CRC equals one pass.
  CHECK(crc32c("56789", 5, crc32c("1234", 4)) == 0xe3069283u);
  // TFRecord mask: rotate right 15, add 0xa282ead8.
  const std::uint32_t c = 0xe3069283u;
  CHECK(masked_crc32c("123456789", 9) == ((c >> 15) | (c << 17)) + 0xa282ead8u);
  CHECK(crc32c_portable("123456789", 9) == 0xe3069283u);
}

TEST_CASE("crc32c's hardware path equals the table at every length and alignment", "[train][tensorboard]") {
  std::vector<unsigned char> buf(4096 + 16);
  std::uint32_t x = 12345;
  for (auto& b : buf) b = static_cast<unsigned char>((x = x * 1103515245u + 12345u) >> 24);
  for (std::size_t off : {0, 1, 3, 7})
    for (std::size_t n : {0, 1, 7, 8, 9, 15, 16, 17, 63, 64, 65, 1000, 4096}) {
      INFO("offset " << off << " length " << n);
      CHECK(crc32c(buf.data() + off, n) == crc32c_portable(buf.data() + off, n));
      CHECK(crc32c(buf.data() + off, n, 0xdeadbeefu) == crc32c_portable(buf.data() + off, n, 0xdeadbeefu));
    }
}

namespace {
std::uint64_t le64(const std::string& s, std::size_t at) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(s[at + static_cast<std::size_t>(i)]);
  return v;
}
std::uint32_t le32(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(s[at + static_cast<std::size_t>(i)]);
  return v;
}
}  // namespace

TEST_CASE("event files have TFRecord framing and read back", "[train][tensorboard]") {
  test::TempDir dir;
  const std::string path = dir / "events.out.tfevents.1.test";
  std::int64_t bytes = 0;
  {
    EventWriter w(path);
    w.add_scalar("return_mean", 0.25f, 100);
    w.add_scalars({{"agent0/value_loss", 1.5f}, {"agent1/value_loss", -2.0f}}, 200);
    w.flush();
    bytes = w.bytes();
  }
  const std::string raw = test::slurp(path);
  REQUIRE(static_cast<std::int64_t>(raw.size()) == bytes);

  // Walk the records by hand: length, masked CRC of the length, payload, masked CRC of the payload.
  std::size_t pos = 0;
  int records = 0;
  while (pos < raw.size()) {
    REQUIRE(raw.size() - pos >= 16);
    const std::uint64_t len = le64(raw, pos);
    CHECK(le32(raw, pos + 8) == masked_crc32c(raw.data() + pos, 8));
    REQUIRE(raw.size() - pos >= 16 + len);
    CHECK(le32(raw, pos + 12 + len) == masked_crc32c(raw.data() + pos + 12, len));
    pos += 16 + len;
    ++records;
  }
  CHECK(pos == raw.size());
  CHECK(records == 3);

  const auto events = read_event_file(path);
  REQUIRE(events.size() == 3);
  CHECK(events[0].file_version == "brain.Event:2");
  CHECK(events[1].step == 100);
  CHECK(events[1].scalars.at("return_mean") == 0.25f);
  CHECK(events[2].step == 200);
  CHECK(events[2].scalars.size() == 2);
  CHECK(events[2].scalars.at("agent1/value_loss") == -2.0f);
  CHECK(events[1].wall_time > 1.6e9);
}

TEST_CASE("a corrupted event file is rejected with the record named", "[train][tensorboard]") {
  test::TempDir dir;
  const std::string path = dir / "events.out.tfevents.2.test";
  {
    EventWriter w(path);
    w.add_scalar("x", 1.0f, 1);
  }
  std::string raw = test::slurp(path);
  raw[raw.size() - 6] ^= 0x01;  // inside the last payload
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << raw;
  }
  CHECK_THROWS_WITH(read_event_file(path), Catch::Contains("bad payload CRC") && Catch::Contains("record 1"));
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << raw.substr(0, raw.size() - 3);
  }
  CHECK_THROWS_WITH(read_event_file(path), Catch::Contains("truncated"));
}

TEST_CASE("an event writer resumes by cutting the file back", "[train][tensorboard]") {
  test::TempDir dir;
  const std::string path = dir / "events.out.tfevents.3.test";
  std::int64_t cut = 0;
  {
    EventWriter w(path);
    w.add_scalar("a", 1.0f, 1);
    w.flush();
    cut = w.bytes();
    w.add_scalar("a", 2.0f, 2);
  }
  {
    EventWriter w(path, cut);
    w.add_scalar("a", 3.0f, 2);
  }
  const auto events = read_event_file(path);
  REQUIRE(events.size() == 3);
  CHECK(events[2].scalars.at("a") == 3.0f);
  CHECK_THROWS_WITH(EventWriter(path, 1'000'000), Catch::Contains("expects at least"));
}

// Fuzz finding (tests/fuzz/tensorboard_fuzz.cpp): a record whose length (with
// a correct length CRC) is near 2^64 overflowed `len + 4` in the bounds check
// and read far past the data (UBSan: pointer overflow).
TEST_CASE("an event record with an absurd length is truncated, not read", "[train][tensorboard][fuzz]") {
  test::TempDir dir;
  const std::string path = dir / "events.out.tfevents.4.test";
  std::string raw(16, '\xff');
  for (int i = 0; i < 8; ++i) raw[static_cast<std::size_t>(i)] = i == 0 ? '\xfc' : '\xff';  // 2^64 - 4
  const std::uint32_t crc = masked_crc32c(raw.data(), 8);
  for (int i = 0; i < 4; ++i) raw[8 + static_cast<std::size_t>(i)] = static_cast<char>((crc >> (8 * i)) & 0xff);
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << raw;
  }
  CHECK_THROWS_WITH(read_event_file(path), Catch::Contains("truncated payload") && Catch::Contains("record 0"));
}
