#include "commands/probe_files.h"

#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "contract/face_files.h"
#include "engine/base/digest.h"
#include "engine/base/errors.h"

namespace probebake::commands {

namespace fs = std::filesystem;
using engine::EngineError;
using engine::ErrorCode;

std::vector<engine::ProbeFile> ReadProbeFiles(const std::string& path, engine::InputOptions& input,
                                              const engine::LoadLimits& limits) {
  std::vector<std::string> paths;
  try {
    paths = contract::ProbeFiles(path);
  } catch (const contract::BadInputError& e) {
    throw EngineError(ErrorCode::kUnreadableInput, e.what());
  }
  engine::ResolveProbeLayout(input, paths.size(), path);
  std::vector<engine::ProbeFile> files;
  for (const std::string& p : paths) {
    const std::vector<std::byte> bytes = engine::ReadFileBytes(p, limits);
    auto text = std::make_shared<const std::string>(reinterpret_cast<const char*>(bytes.data()),
                                                    bytes.size());
    files.push_back({text, engine::Sha256Hex(std::string_view(*text))});
  }
  return files;
}

std::string ReadInputText(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw EngineError(ErrorCode::kUnreadableInput, path + ": cannot open " + what);
  std::ostringstream s;
  s << in.rdbuf();
  if (!in && !in.eof())
    throw EngineError(ErrorCode::kUnreadableInput, path + ": cannot read " + what);
  return s.str();
}

ValidationSummary ValidateJob(engine::Job job, std::span<const engine::ProbeFile> files,
                              const engine::LoadLimits& limits, const std::string& name) {
  const engine::Probe probe = engine::LoadProbeFiles(files, job.input, limits, name);
  engine::Resolve(job, probe.cube.size);
  ValidationSummary s;
  s.job = std::move(job);
  s.layout = probe.layout;
  s.width = probe.width;
  s.height = probe.height;
  s.face_size = probe.cube.size;
  s.sanitized = probe.sanitized;
  s.probe_digest = probe.digest;
  return s;
}

}  // namespace probebake::commands
