#include "train/run_dir.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "sim/json_int.h"
#include "train/crc32c.h"

namespace seac::train {

namespace fs = std::filesystem;

namespace {

constexpr const char* kManifestFormat = "seac-manifest-1";

[[noreturn]] void fail_errno(const std::string& what, int err) {
  throw std::runtime_error(what + ": " + std::strerror(err));
}

// Writes all of `contents` to `fd`; returns 0 or the errno of the failure.
int write_all(int fd, const std::string& contents) {
  const char* p = contents.data();
  std::size_t left = contents.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  return ::fsync(fd) == 0 ? 0 : errno;
}

std::string crc_hex(std::string_view bytes) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%08x", crc32c(bytes.data(), bytes.size()));
  return buf;
}

}  // namespace

void sync_dir(const std::string& dir) {
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) fail_errno("cannot open directory " + dir, errno);
  const int err = ::fsync(fd) == 0 ? 0 : errno;
  ::close(fd);
  if (err != 0 && err != EINVAL) fail_errno("cannot sync directory " + dir, err);
}

void write_file_atomic(const std::string& path, const std::string& contents) {
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail_errno("cannot write " + tmp, errno);
  int err = write_all(fd, contents);
  if (::close(fd) != 0 && err == 0) err = errno;
  if (err != 0) {
    ::unlink(tmp.c_str());
    fail_errno("cannot write " + path, err);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    err = errno;
    ::unlink(tmp.c_str());
    fail_errno("cannot rename " + tmp + " to " + path, err);
  }
  sync_dir(fs::path(path).parent_path().string());
}

std::string manifest_json(const std::vector<ManifestEntry>& files) {
  nlohmann::json f = nlohmann::json::object();
  for (const auto& e : files) f[e.name] = {{"bytes", e.contents.size()}, {"crc32c", crc_hex(e.contents)}};
  return nlohmann::json{{"format", kManifestFormat}, {"files", f}}.dump(1) + "\n";
}

void verify_manifest(const std::string& dir, const std::vector<std::string>& required) {
  const std::string mpath = (fs::path(dir) / "manifest.json").string();
  std::error_code ec;
  if (!fs::is_regular_file(mpath, ec))
    throw std::runtime_error("checkpoint " + dir + " is incomplete (no manifest.json); it was not finished");
  const nlohmann::json m = read_json_file(mpath);
  if (!m.is_object() || !m.contains("format") || m["format"] != kManifestFormat || !m.contains("files") ||
      !m["files"].is_object() || m["files"].empty())
    throw std::runtime_error(mpath + ": not a " + std::string(kManifestFormat) + " file");
  for (const auto& name : required)
    if (!m["files"].contains(name)) throw std::runtime_error(mpath + ": does not list " + name);
  for (const auto& [name, e] : m["files"].items()) {
    const std::string file = (fs::path(dir) / name).string();
    if (name.empty() || name.find('/') != std::string::npos || !e.is_object() || !e.contains("bytes") ||
        !e["bytes"].is_number_unsigned() || !e.contains("crc32c") || !e["crc32c"].is_string())
      throw std::runtime_error(mpath + ": malformed entry for '" + name + "'");
    if (!fs::is_regular_file(file, ec)) throw std::runtime_error(file + ": missing (listed in " + mpath + ")");
    const std::string bytes = read_text_file(file);
    const auto want = e["bytes"].get<std::uint64_t>();
    if (bytes.size() != want)
      throw std::runtime_error(file + ": " + std::to_string(bytes.size()) + " bytes, the manifest says " +
                               std::to_string(want) + " (truncated or overwritten)");
    if (crc_hex(bytes) != e["crc32c"].get<std::string>())
      throw std::runtime_error(file + ": checksum mismatch (corrupt file)");
  }
}

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

nlohmann::json read_json_file(const std::string& path) {
  const std::string text = read_text_file(path);
  try {
    const nlohmann::json j = sim::parse_json_limited(text);
    if (j.is_discarded()) {
      const nlohmann::json again = nlohmann::json::parse(text);  // throws the parser's message
      (void)again;
    }
    return j;
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(path + ": not valid JSON (" + e.what() + ")");
  } catch (const sim::Error& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

bool dir_nonempty(const std::string& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return false;
  if (!fs::is_directory(dir, ec)) return true;
  return fs::directory_iterator(dir, ec) != fs::directory_iterator();
}

std::string resolve_checkpoint(const std::string& path, bool best) {
  std::error_code ec;
  if (fs::is_regular_file(fs::path(path) / "trainer.json", ec)) {
    if (best) throw std::runtime_error(path + " is a checkpoint, --best needs a run directory");
    return path;
  }
  if (!fs::is_directory(path, ec)) throw std::runtime_error(path + ": no such run directory or checkpoint");
  const fs::path ckpts = fs::path(path) / "checkpoints";
  const fs::path pointer = ckpts / (best ? "best.json" : "latest.json");
  if (!fs::is_regular_file(pointer, ec)) {
    if (!fs::is_regular_file(fs::path(path) / "config.json", ec))
      throw std::runtime_error(path + " is neither a run directory (no config.json) nor a checkpoint (no trainer.json)");
    throw std::runtime_error(path + " has no " + (best ? "best" : "") + " checkpoint yet (" + pointer.string() +
                             " missing)");
  }
  const auto j = read_json_file(pointer.string());
  if (!j.is_object() || !j.contains("dir") || !j["dir"].is_string())
    throw std::runtime_error(pointer.string() + ": missing \"dir\"");
  const fs::path dir = ckpts / j["dir"].get<std::string>();
  if (!fs::is_regular_file(dir / "trainer.json", ec))
    throw std::runtime_error(pointer.string() + " names " + dir.string() + ", which is not a checkpoint");
  return dir.string();
}

}  // namespace seac::train
