#include "sim/physics/mujoco_util.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

namespace seac::sim::physics {

std::string fill_template(const std::string& text, const std::map<std::string, std::string>& values,
                          const std::string& what) {
  std::string out;
  out.reserve(text.size() + 64);
  std::size_t pos = 0;
  while (true) {
    const std::size_t open = text.find("{{", pos);
    if (open == std::string::npos) {
      out.append(text, pos, std::string::npos);
      break;
    }
    const std::size_t close = text.find("}}", open + 2);
    if (close == std::string::npos)
      throw Error("model template " + what + ": unterminated placeholder at offset " + std::to_string(open));
    out.append(text, pos, open - pos);
    const std::string key = text.substr(open + 2, close - open - 2);
    const auto it = values.find(key);
    if (it == values.end()) throw Error("model template " + what + ": no value for placeholder {{" + key + "}}");
    out += it->second;
    pos = close + 2;
  }
  return out;
}

ModelPtr load_model_from_string(const std::string& xml, const std::string& what) {
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* name = "seac_scene.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0)
    throw Error(what + ": MuJoCo virtual file system refused a file of " + std::to_string(xml.size()) + " bytes");
  const int idx = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[idx], xml.data(), xml.size());
  char err[1000] = {0};
  mjModel* m = mj_loadXML(name, vfs.get(), err, sizeof(err));
  mj_deleteVFS(vfs.get());
  if (m == nullptr) throw Error(what + ": MuJoCo: " + std::string(err));
  return ModelPtr(m);
}

ModelPtr load_model_from_file(const std::string& path) {
  {
    std::ifstream probe(path);
    if (!probe) throw Error("model file \"" + path + "\" cannot be read");
  }
  char err[1000] = {0};
  mjModel* m = mj_loadXML(path.c_str(), nullptr, err, sizeof(err));
  if (m == nullptr) throw Error("model file \"" + path + "\": MuJoCo: " + std::string(err));
  return ModelPtr(m);
}

ModelPtr copy_model(const mjModel* m) {
  mjModel* c = mj_copyModel(nullptr, m);
  if (c == nullptr) throw Error("MuJoCo: mj_copyModel failed");
  return ModelPtr(c);
}

DataPtr make_data(const mjModel* m) {
  mjData* d = mj_makeData(m);
  if (d == nullptr) throw Error("MuJoCo: mj_makeData failed");
  return DataPtr(d);
}

int require_id(const mjModel* m, mjtObj type, const std::string& name) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) throw Error("model lacks the " + std::string(mju_type2Str(type)) + " \"" + name + "\"");
  return id;
}

int warning_count(const mjData* d) {
  int n = 0;
  for (int i = 0; i < mjNWARNING; ++i) n += d->warning[i].number;
  return n;
}

std::string warning_text(const mjData* d) {
  static const char* names[mjNWARNING] = {"inertia", "contactfull", "cnstrfull", "vgeomfull",
                                          "badqpos", "badqvel", "badqacc", "badctrl"};
  std::string out;
  for (int i = 0; i < mjNWARNING; ++i)
    if (d->warning[i].number > 0)
      out += (out.empty() ? "" : ", ") + std::string(names[i]) + " x" + std::to_string(d->warning[i].number);
  return out.empty() ? "none" : out;
}

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

}  // namespace seac::sim::physics
