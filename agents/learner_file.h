// The learner file's framing, shared by the actor-critic and Q-learner
// files (internal to seac::agents): the magic, a Writer/Reader of plain
// values, vectors and strings, and the checksum. Every learner file starts
// with the magic, a uint32 version and the algorithm's name, so that a file
// of one learner kind loaded into another is refused by name.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <unistd.h>

#include "agents/hyperparams.h"

namespace seac::agents {

constexpr char kMagic[8] = {'S', 'E', 'A', 'C', 'L', 'R', 'N', '1'};
// The evaluation generator's stream, xor-ed into the seed it is given.
constexpr std::uint64_t kEvalStream = 0x5eac5eac5eac5eacULL;

// FNV-1a, one byte at a time.
inline std::uint64_t fnv1a(const char* data, std::size_t n) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 0x100000001b3ULL;
  }
  return h;
}

// FNV-1a over 8-byte words (then the tail bytes): the same mixing, 8 times
// fewer steps, for files of hundreds of megabytes (replay buffers).
inline std::uint64_t fnv1a_words(const char* data, std::size_t n) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    std::uint64_t w;
    std::memcpy(&w, data + i, 8);
    h ^= w;
    h *= 0x100000001b3ULL;
  }
  for (; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 0x100000001b3ULL;
  }
  return h;
}

class Writer {
 public:
  template <typename T>
  void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    buf_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  template <typename T>
  void vec(const std::vector<T>& v) {
    pod<std::uint64_t>(v.size());
    // an empty vector's data() may be null (the other kind's actions)
    if (!v.empty()) buf_.append(reinterpret_cast<const char*>(v.data()), sizeof(T) * v.size());
  }
  // n values from `p`, framed as vec() frames a vector.
  template <typename T>
  void span(const T* p, std::size_t n) {
    pod<std::uint64_t>(n);
    if (n > 0) buf_.append(reinterpret_cast<const char*>(p), sizeof(T) * n);
  }
  void str(const std::string& s) {
    pod<std::uint64_t>(s.size());
    buf_.append(s);
  }
  std::string& bytes() { return buf_; }

 private:
  std::string buf_;
};

class Reader {
 public:
  Reader(const std::string& buf, std::string path) : buf_(buf), path_(std::move(path)) {}
  template <typename T>
  T pod() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, buf_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  template <typename T>
  std::vector<T> vec(std::size_t expected, const char* what) {
    const auto n = pod<std::uint64_t>();
    if (n != expected)
      fail(std::string(what) + " has " + std::to_string(n) + " values, the learner expects " +
           std::to_string(expected));
    need(sizeof(T) * n);
    std::vector<T> v(n);
    if (n > 0) std::memcpy(v.data(), buf_.data() + pos_, sizeof(T) * n);
    pos_ += sizeof(T) * n;
    return v;
  }
  // A vector of exactly `n` values (as vec()), copied straight into `dst`.
  template <typename T>
  void span(T* dst, std::size_t n, const char* what) {
    const auto have = pod<std::uint64_t>();
    if (have != n)
      fail(std::string(what) + " has " + std::to_string(have) + " values, the learner expects " + std::to_string(n));
    need(sizeof(T) * n);
    if (n > 0) std::memcpy(dst, buf_.data() + pos_, sizeof(T) * n);
    pos_ += sizeof(T) * n;
  }
  std::string str() {
    const auto n = pod<std::uint64_t>();
    need(n);
    std::string s = buf_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  bool at_checksum() const { return pos_ + 8 == buf_.size(); }
  std::size_t remaining() const { return buf_.size() - pos_; }
  [[noreturn]] void fail(const std::string& what) const {
    // `what` may quote bytes of the file (a stored algorithm name).
    throw std::runtime_error(one_line("checkpoint '" + path_ + "': " + what));
  }

 private:
  void need(std::size_t n) const {
    if (n > buf_.size() - pos_) fail("truncated");
  }
  const std::string& buf_;
  std::string path_;
  std::size_t pos_ = 8;  // after the magic
};

// `bytes` to `path` through a temporary file and a rename (a learner's save()).
inline void write_learner_file(const std::string& path, const std::string& bytes) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error("learner save: cannot write '" + tmp + "'");
    f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    f.flush();
    if (!f) {
      std::remove(tmp.c_str());
      throw std::runtime_error("learner save: write to '" + tmp + "' failed");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error("learner save: cannot rename '" + tmp + "' to '" + path + "'");
  }
}

// The whole file (a learner's load()); throws naming it when it cannot be opened.
inline std::string read_learner_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("checkpoint '" + path + "': cannot open");
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// Refuses, by name, a file written by another algorithm's learner (before
// the checksum, which the two learner kinds compute differently): when the
// file's header names a known algorithm other than `mine`. A header that
// does not parse is left to the checksum.
inline void check_algorithm(const std::string& buf, const std::string& path, const std::string& mine) {
  std::string theirs;
  try {
    Reader r(buf, path);
    (void)r.pod<std::uint32_t>();
    theirs = r.str();
  } catch (const std::runtime_error&) {
    return;
  }
  bool known = false;
  for (Algo a : {Algo::kSeac, Algo::kIac, Algo::kSnac, Algo::kIql, Algo::kSeql}) known = known || theirs == algo_name(a);
  if (known && theirs != mine)
    Reader(buf, path).fail("algorithm '" + theirs + "' does not match the learner's " + mine);
}

// The checks every learner file passes before its fields are read: the
// magic, the algorithm (by name, see check_algorithm) and the checksum of
// everything before the last 8 bytes, computed by `sum`.
inline void check_learner_file(const std::string& buf, const std::string& path, const std::string& mine,
                               std::uint64_t (*sum)(const char*, std::size_t)) {
  if (buf.size() < sizeof(kMagic) + 8 || std::memcmp(buf.data(), kMagic, sizeof(kMagic)) != 0)
    Reader(buf, path).fail("not a seac learner checkpoint");
  check_algorithm(buf, path, mine);
  std::uint64_t stored_sum;
  std::memcpy(&stored_sum, buf.data() + buf.size() - 8, 8);
  if (sum(buf.data(), buf.size() - 8) != stored_sum) Reader(buf, path).fail("checksum mismatch (corrupt file)");
}

}  // namespace seac::agents
