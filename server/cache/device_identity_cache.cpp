#include "cache/device_identity_cache.h"

#include <dlfcn.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <system_error>
#include <vector>

#include "cache/disk_blob_store.h"
#include "engine/base/digest.h"
#include "engine/opencl/cl_api.h"
#include "engine/opencl/kernel_sources.h"

extern char** environ;

namespace probebake::cache {

namespace fs = std::filesystem;

namespace {

std::string ReadAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// "path size mtime" of a file, after symlinks; "path missing" when it does not exist.
std::string FileStamp(const fs::path& path) {
  std::error_code ec;
  const fs::path real = fs::canonical(path, ec);
  if (ec) return path.string() + " missing";
  const auto size = fs::file_size(real, ec);
  const auto mtime = fs::last_write_time(real, ec).time_since_epoch().count();
  return real.string() + " " + std::to_string(size) + " " + std::to_string(mtime);
}

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string part;
  while (std::getline(in, part, sep))
    if (!part.empty()) out.push_back(part);
  return out;
}

// The folder of the ICD loader the process links (dladdr on one of its functions).
std::string LoaderPath() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&clGetPlatformIDs), &info) != 0 && info.dli_fname) {
    return info.dli_fname;
  }
  return "";
}

// Where the dynamic linker would look for a vendor library named without a folder.
fs::path ResolveLibrary(const std::string& name, const std::string& loader) {
  if (name.find('/') != std::string::npos) return name;
  std::vector<std::string> dirs;
  if (const char* p = std::getenv("LD_LIBRARY_PATH")) dirs = Split(p, ':');
  if (!loader.empty()) {
    const fs::path d = fs::path(loader).parent_path();
    dirs.push_back(d.string());
    dirs.push_back((fs::path("/lib") / d.filename()).string());  // multiarch: /lib/<triplet>
  }
  for (const char* d : {"/usr/local/lib", "/usr/lib", "/lib"}) dirs.emplace_back(d);
  std::error_code ec;
  for (const std::string& d : dirs)
    if (fs::exists(fs::path(d) / name, ec)) return fs::path(d) / name;
  return name;
}

std::string CpuDescription() {
  std::ifstream in("/proc/cpuinfo");
  std::string line, out;
  while (std::getline(in, line) && !line.empty()) {
    for (const char* k : {"vendor_id", "cpu family", "model", "model name", "stepping", "flags"}) {
      if (line.rfind(k, 0) == 0 && line.find(':') != std::string::npos &&
          line.substr(0, line.find(':')).find_last_not_of(" \t") + 1 == std::string(k).size()) {
        out += line + "\n";
      }
    }
  }
  return out;
}

fs::path RecordPath(const std::string& cache_dir, const std::string& fingerprint) {
  return fs::path(cache_dir) / "device" / fingerprint;
}

std::string RecordBody(const engine::EngineIdentity& id) {
  return "probebake.device/1\nengine_version " + id.engine_version + "\nkernel_digest " +
         id.kernel_digest + "\nbuild_options " + id.build_options + "\ndevice " + id.device +
         "\ndriver " + id.driver + "\n";
}

}  // namespace

std::string DeviceFingerprint(const engine::opencl::RuntimeConfig& config) {
  std::string t = "probebake.device-fingerprint/1\n";
  t += "engine_version " + std::string(engine::kEngineVersion) + "\n";
  t += "kernel_digest " + std::string(engine::EmbeddedKernelSetDigest()) + "\n";
  t += "platform " + config.platform + "\ndevice " + config.device + "\ncache_dir " +
       config.cache_dir + "\ndenorms_are_zero " + (config.denorms_are_zero ? "1" : "0") + "\n";

  std::vector<std::string> env;
  for (char** e = environ; e && *e; ++e) {
    const std::string v = *e;
    for (const char* prefix : {"OCL_ICD_", "OPENCL_", "POCL_", "CUDA_VISIBLE_DEVICES=",
                               "ROCR_VISIBLE_DEVICES=", "LD_LIBRARY_PATH=", "LD_PRELOAD="}) {
      if (v.rfind(prefix, 0) == 0) env.push_back(v);
    }
  }
  std::sort(env.begin(), env.end());
  for (const std::string& v : env) t += "env " + v + "\n";

  const std::string loader = LoaderPath();
  t += "loader " + FileStamp(loader) + "\n";
  t += "ld.so.cache " + FileStamp("/etc/ld.so.cache") + "\n";
  // The ICD registry as the loader reads it.
  std::vector<fs::path> icds;
  const char* vendors = std::getenv("OCL_ICD_VENDORS");
  const fs::path registry = vendors && *vendors ? fs::path(vendors) : "/etc/OpenCL/vendors";
  std::error_code ec;
  if (fs::is_directory(registry, ec)) {
    for (const auto& f : fs::directory_iterator(registry, ec))
      if (f.path().extension() == ".icd") icds.push_back(f.path());
  } else {
    icds.push_back(registry);
  }
  std::sort(icds.begin(), icds.end());
  for (const fs::path& icd : icds) {
    std::string library = ReadAll(icd);
    library.erase(library.find_last_not_of(" \t\r\n") + 1);
    t += "icd " + icd.string() + " " + library + "\n";
    t += "library " + FileStamp(ResolveLibrary(library, loader)) + "\n";
  }
  t += "cpu\n" + CpuDescription();
  t += "dpkg " + FileStamp("/var/lib/dpkg/status") + "\n";
  return engine::Sha256Hex(t);
}

std::optional<engine::EngineIdentity> RecordedIdentity(const std::string& cache_dir,
                                                       const std::string& fingerprint) {
  const std::string text = ReadAll(RecordPath(cache_dir, fingerprint));
  const std::size_t check = text.rfind("check ");
  if (check == std::string::npos ||
      text.compare(check, std::string::npos,
                   "check " + engine::Sha256Hex(std::string_view(text).substr(0, check)) + "\n") !=
          0) {
    return std::nullopt;
  }
  engine::EngineIdentity id;
  std::istringstream in(text.substr(0, check));
  std::string line;
  if (!std::getline(in, line) || line != "probebake.device/1") return std::nullopt;
  const auto field = [&](const char* name, std::string& out) {
    const std::string prefix = std::string(name) + " ";
    if (!std::getline(in, line) || line.rfind(prefix, 0) != 0) return false;
    out = line.substr(prefix.size());
    return true;
  };
  if (!field("engine_version", id.engine_version) || !field("kernel_digest", id.kernel_digest) ||
      !field("build_options", id.build_options) || !field("device", id.device) ||
      !field("driver", id.driver)) {
    return std::nullopt;
  }
  // Also in the fingerprint; checked again so a record never outlives the binary that wrote it.
  if (id.engine_version != engine::kEngineVersion ||
      id.kernel_digest != engine::EmbeddedKernelSetDigest()) {
    return std::nullopt;
  }
  return id;
}

void RecordIdentity(const std::string& cache_dir, const std::string& fingerprint,
                    const engine::EngineIdentity& identity) {
  for (const std::string* s : {&identity.build_options, &identity.device, &identity.driver}) {
    if (s->find('\n') != std::string::npos) return;  // not representable: no record
  }
  if (const auto old = RecordedIdentity(cache_dir, fingerprint);
      old && RecordBody(*old) == RecordBody(identity)) {
    return;
  }
  const std::string body = RecordBody(identity);
  try {
    WriteFileAtomic(RecordPath(cache_dir, fingerprint),
                    body + "check " + engine::Sha256Hex(body) + "\n", 0);
  } catch (const std::exception&) {
    // Best effort (see the header).
  }
}

}  // namespace probebake::cache
