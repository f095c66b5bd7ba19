#include "service/preview_command.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "engine/errors.h"

namespace probebake::service {

using engine::EngineError;
using engine::ErrorCode;

std::string PreviewSpecText(const std::string& spec_path) {
  std::string text = kDefaultPreviewSpec;
  if (!spec_path.empty()) {
    std::ifstream in(spec_path);
    if (!in) throw EngineError(ErrorCode::kIo, spec_path + ": cannot open spec");
    std::ostringstream s;
    s << in.rdbuf();
    text = s.str();
  }
  nlohmann::json spec;
  try {
    spec = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw EngineError(
        ErrorCode::kInvalidSpec,
        (spec_path.empty() ? "default preview spec" : spec_path) + ": not valid JSON: " + e.what());
  }
  if (!spec.is_object()) {
    throw EngineError(ErrorCode::kInvalidSpec, spec_path + ": the spec must be a JSON object");
  }
  if (!spec.contains("preview")) spec["preview"] = nlohmann::json::object();
  return spec.dump(2);
}

int RunPreviewCommand(BakeCommandOptions options) {
  const std::string text = PreviewSpecText(options.spec);
  namespace fs = std::filesystem;
  std::string templ = (fs::temp_directory_path() / "probebaked-preview-XXXXXX").string();
  const int fd = ::mkstemp(templ.data());
  if (fd < 0) throw EngineError(ErrorCode::kIo, templ + ": cannot create the preview spec file");
  {
    std::ofstream out(templ);
    out << text << "\n";
    if (!out.flush()) {
      ::close(fd);
      fs::remove(templ);
      throw EngineError(ErrorCode::kIo, templ + ": cannot write the preview spec file");
    }
  }
  ::close(fd);
  options.spec = templ;
  int rc = 0;
  try {
    rc = RunBakeCommand(options);
  } catch (...) {
    std::error_code ec;
    fs::remove(templ, ec);
    throw;
  }
  std::error_code ec;
  fs::remove(templ, ec);
  return rc;
}

}  // namespace probebake::service
