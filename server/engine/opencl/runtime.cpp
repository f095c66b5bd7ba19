#include "engine/opencl/runtime.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <set>

#include "engine/opencl/kernel_sources.h"

namespace probebake::engine::opencl {

namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

bool IsIndex(const std::string& s) {
  return !s.empty() &&
         std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); });
}

// Picks the entry of `names` that `want` denotes (index or case-insensitive substring); -1 if none.
int Pick(const std::vector<std::string>& names, const std::string& want) {
  if (want.empty()) return names.empty() ? -1 : 0;
  if (IsIndex(want)) {
    const unsigned long i = std::stoul(want);
    return i < names.size() ? static_cast<int>(i) : -1;
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (Lower(names[i]).find(Lower(want)) != std::string::npos) return static_cast<int>(i);
  }
  return -1;
}

std::string PlatformString(cl_platform_id p, cl_platform_info what) {
  std::size_t n = 0;
  Check(clGetPlatformInfo(p, what, 0, nullptr, &n), "clGetPlatformInfo");
  std::string s(n, '\0');
  Check(clGetPlatformInfo(p, what, n, s.data(), nullptr), "clGetPlatformInfo");
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

std::string DeviceString(cl_device_id d, cl_device_info what) {
  std::size_t n = 0;
  Check(clGetDeviceInfo(d, what, 0, nullptr, &n), "clGetDeviceInfo");
  std::string s(n, '\0');
  Check(clGetDeviceInfo(d, what, n, s.data(), nullptr), "clGetDeviceInfo");
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

std::string Joined(const std::vector<std::string>& names) {
  std::string s;
  for (std::size_t i = 0; i < names.size(); ++i) {
    s += (i ? ", " : "") + std::to_string(i) + ": \"" + names[i] + "\"";
  }
  return s.empty() ? "none" : s;
}

const KernelSource* FindSource(std::string_view file) {
  for (const KernelSource& k : EmbeddedKernelSources()) {
    if (k.name == file) return &k;
  }
  return nullptr;
}

void AppendResolved(std::string_view file, std::set<std::string, std::less<>>& seen,
                    std::string& out) {
  const KernelSource* src = FindSource(file);
  if (!src) {
    throw EngineError(ErrorCode::kInternal,
                      "OpenCL kernel source \"" + std::string(file) + "\" is not embedded");
  }
  seen.emplace(file);
  std::string_view text = src->text;
  while (!text.empty()) {
    const std::size_t eol = text.find('\n');
    const std::string_view line =
        text.substr(0, eol == std::string_view::npos ? text.size() : eol + 1);
    text.remove_prefix(line.size());
    const std::size_t hash = line.find_first_not_of(" \t");
    if (hash != std::string_view::npos && line.substr(hash).starts_with("#include \"")) {
      const std::size_t b = line.find('"') + 1, e = line.find('"', b);
      const std::string_view inc = line.substr(b, e - b);
      if (!seen.count(inc)) AppendResolved(inc, seen, out);
      out += "\n";
      continue;
    }
    out += line;
  }
}

}  // namespace

RuntimeConfig WithEnvironment(RuntimeConfig config) {
  const auto apply = [](const char* name, std::string& field) {
    const char* v = std::getenv(name);
    if (v && *v) field = v;
  };
  apply("PROBEBAKE_CL_PLATFORM", config.platform);
  apply("PROBEBAKE_CL_DEVICE", config.device);
  apply("PROBEBAKE_CL_CACHE_DIR", config.cache_dir);
  return config;
}

std::string ResolveKernelSource(std::string_view file) {
  std::set<std::string, std::less<>> seen;
  std::string out;
  AppendResolved(file, seen, out);
  return out;
}

Runtime::Runtime(const RuntimeConfig& config) {
  const auto t0 = Clock::now();
  if (!config.cache_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(config.cache_dir, ec);
    if (ec) {
      throw EngineError(ErrorCode::kDevice, "opencl.cache_dir: cannot create \"" +
                                                config.cache_dir + "\": " + ec.message());
    }
    // Must precede the first OpenCL call of the process: PoCL reads it when it initialises.
    ::setenv("POCL_CACHE_DIR", config.cache_dir.c_str(), 1);
  }
  if (const char* v = std::getenv("POCL_CACHE_DIR")) cache_dir_ = v;

  cl_uint np = 0;
  cl_int rc = clGetPlatformIDs(0, nullptr, &np);
  if (rc == -1001 || np == 0) {
    throw ClError(rc == CL_SUCCESS ? CL_DEVICE_NOT_FOUND : rc,
                  "clGetPlatformIDs (no OpenCL platform is installed; Debian: pocl-opencl-icd)");
  }
  Check(rc, "clGetPlatformIDs");
  std::vector<cl_platform_id> platforms(np);
  Check(clGetPlatformIDs(np, platforms.data(), nullptr), "clGetPlatformIDs");
  std::vector<std::string> pnames;
  for (cl_platform_id p : platforms) pnames.push_back(PlatformString(p, CL_PLATFORM_NAME));

  // Candidate (platform, device) pairs in selection order.
  std::vector<std::string> tried;
  for (std::size_t pi = 0; pi < platforms.size(); ++pi) {
    if (!config.platform.empty()) {
      const bool match = IsIndex(config.platform)
                             ? std::stoul(config.platform) == pi
                             : Lower(pnames[pi]).find(Lower(config.platform)) != std::string::npos;
      if (!match) continue;
    }
    cl_uint nd = 0;
    if (clGetDeviceIDs(platforms[pi], CL_DEVICE_TYPE_ALL, 0, nullptr, &nd) != CL_SUCCESS || nd == 0)
      continue;
    std::vector<cl_device_id> devices(nd);
    Check(clGetDeviceIDs(platforms[pi], CL_DEVICE_TYPE_ALL, nd, devices.data(), nullptr),
          "clGetDeviceIDs");
    std::vector<std::string> dnames;
    for (cl_device_id d : devices) {
      dnames.push_back(DeviceString(d, CL_DEVICE_NAME));
      tried.push_back(pnames[pi] + " / " + dnames.back());
    }
    int chosen = -1;
    if (config.device.empty()) {
      for (std::size_t di = 0; di < devices.size() && chosen < 0; ++di) {
        cl_device_type type = 0;
        Check(clGetDeviceInfo(devices[di], CL_DEVICE_TYPE, sizeof type, &type, nullptr),
              "clGetDeviceInfo");
        if (type & CL_DEVICE_TYPE_CPU) chosen = static_cast<int>(di);
      }
      if (chosen < 0) chosen = 0;
    } else {
      chosen = Pick(dnames, config.device);
    }
    if (chosen < 0) continue;
    platform_ = platforms[pi];
    device_ = devices[chosen];
    platform_name_ = pnames[pi];
    device_name_ = dnames[chosen];
    break;
  }
  if (!device_) {
    throw ClError(CL_DEVICE_NOT_FOUND, "device selection (opencl.platform \"" + config.platform +
                                           "\", opencl.device \"" + config.device +
                                           "\"; platforms: " + Joined(pnames) +
                                           "; devices: " + Joined(tried) + ")");
  }
  driver_version_ = DeviceString(device_, CL_DRIVER_VERSION);
  cl_bool available = CL_FALSE, compiler = CL_FALSE;
  Check(clGetDeviceInfo(device_, CL_DEVICE_AVAILABLE, sizeof available, &available, nullptr),
        "clGetDeviceInfo");
  Check(clGetDeviceInfo(device_, CL_DEVICE_COMPILER_AVAILABLE, sizeof compiler, &compiler, nullptr),
        "clGetDeviceInfo");
  if (!available) throw ClError(CL_DEVICE_NOT_AVAILABLE, "device \"" + device_name_ + "\"");
  if (!compiler) throw ClError(CL_COMPILER_NOT_AVAILABLE, "device \"" + device_name_ + "\"");

  const cl_context_properties props[] = {CL_CONTEXT_PLATFORM,
                                         reinterpret_cast<cl_context_properties>(platform_), 0};
  cl_int err = CL_SUCCESS;
  context_ = Context(clCreateContext(props, 1, &device_, nullptr, nullptr, &err));
  Check(err, "clCreateContext");
  build_options_ = "-cl-std=CL1.2";
  if (config.denorms_are_zero) build_options_ += " -cl-denorms-are-zero";
  init_ms_ = MsSince(t0);
}

std::string_view Runtime::kernel_digest() const { return EmbeddedKernelSetDigest(); }

Program Runtime::Build(std::string_view name, const std::string& source) {
  const char* text = source.c_str();
  const std::size_t length = source.size();
  cl_int err = CL_SUCCESS;
  Program program(clCreateProgramWithSource(context_.get(), 1, &text, &length, &err));
  Check(err, "clCreateProgramWithSource", name);
  err = clBuildProgram(program.get(), 1, &device_, build_options_.c_str(), nullptr, nullptr);
  if (err != CL_SUCCESS) {
    std::size_t n = 0;
    std::string log;
    if (clGetProgramBuildInfo(program.get(), device_, CL_PROGRAM_BUILD_LOG, 0, nullptr, &n) ==
        CL_SUCCESS) {
      log.resize(n);
      clGetProgramBuildInfo(program.get(), device_, CL_PROGRAM_BUILD_LOG, n, log.data(), nullptr);
      while (!log.empty() && (log.back() == '\0' || log.back() == '\n')) log.pop_back();
    }
    throw ClError(err, "clBuildProgram", ClErrorContext{std::string(name), build_options_, log});
  }
  return program;
}

cl_program Runtime::ProgramFor(std::string_view name) {
  std::shared_ptr<ProgramSlot> slot;
  {
    std::lock_guard lock(mutex_);
    auto it = programs_.find(name);
    if (it == programs_.end())
      it = programs_.emplace(std::string(name), std::make_shared<ProgramSlot>()).first;
    slot = it->second;
  }
  std::lock_guard build(slot->mutex);
  if (!slot->program) {
    const auto t0 = Clock::now();
    slot->program = Build(name, ResolveKernelSource(std::string(name) + ".cl"));
    std::lock_guard lock(mutex_);
    records_.push_back({std::string(name), MsSince(t0)});
  }
  return slot->program.get();
}

Kernel Runtime::NewKernel(std::string_view name) {
  cl_program program = ProgramFor(name);
  cl_int err = CL_SUCCESS;
  const std::string n(name);
  Kernel kernel(clCreateKernel(program, n.c_str(), &err));
  Check(err, "clCreateKernel", name);
  return kernel;
}

Queue Runtime::NewQueue() {
  cl_int err = CL_SUCCESS;
  Queue queue(clCreateCommandQueue(context_.get(), device_, 0, &err));
  Check(err, "clCreateCommandQueue");
  return queue;
}

Buffer Runtime::NewBuffer(cl_mem_flags flags, std::size_t bytes, const void* host) {
  cl_int err = CL_SUCCESS;
  // OpenCL refuses empty buffers: tiny ones get 16 bytes, their data copied into a padded block.
  constexpr std::size_t kMin = 16;
  unsigned char padded[kMin] = {};
  if (host && bytes < kMin) {
    std::memcpy(padded, host, bytes);
    host = padded;
    flags &= ~static_cast<cl_mem_flags>(CL_MEM_USE_HOST_PTR);
  }
  if (host && !(flags & CL_MEM_USE_HOST_PTR)) flags |= CL_MEM_COPY_HOST_PTR;
  Buffer buffer(clCreateBuffer(context_.get(), flags, std::max(bytes, kMin),
                               host ? const_cast<void*>(host) : nullptr, &err));
  Check(err, "clCreateBuffer");
  return buffer;
}

std::vector<BuildRecord> Runtime::BuildAll() {
  std::vector<BuildRecord> out;
  for (const KernelSource& k : EmbeddedKernelSources()) {
    if (!k.name.ends_with(".cl")) continue;
    const std::string_view stem = k.name.substr(0, k.name.size() - 3);
    const auto t0 = Clock::now();
    ProgramFor(stem);
    out.push_back({std::string(stem), MsSince(t0)});
  }
  return out;
}

std::vector<BuildRecord> Runtime::build_records() const {
  std::lock_guard lock(mutex_);
  return records_;
}

Program Runtime::BuildSource(std::string_view name, std::string_view source) {
  return Build(name, std::string(source));
}

}  // namespace probebake::engine::opencl
