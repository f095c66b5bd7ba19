#include "engine/base/output_files.h"

#include <algorithm>
#include <fstream>

#include "engine/base/digest.h"
#include "engine/base/errors.h"

namespace probebake::engine {

const OutputFile& OutputFiles::Add(std::string name, std::string bytes) {
  if (name.empty() || name.find('/') != std::string::npos || name == "." || name == "..") {
    throw EngineError(ErrorCode::kInternal, "output file name \"" + name + "\" is not a file name");
  }
  const auto at =
      std::lower_bound(files_.begin(), files_.end(), name,
                       [](const OutputFile& f, const std::string& n) { return f.name < n; });
  if (at != files_.end() && at->name == name) {
    throw EngineError(ErrorCode::kInternal, "output file " + name + " is written twice");
  }
  OutputFile f;
  f.sha256 = Sha256Hex(std::string_view(bytes));
  f.bytes = std::make_shared<const std::string>(std::move(bytes));
  f.name = std::move(name);
  return *files_.insert(at, std::move(f));
}

const OutputFile* OutputFiles::Find(std::string_view name) const {
  for (const OutputFile& f : files_)
    if (f.name == name) return &f;
  return nullptr;
}

void OutputFiles::WriteTo(const std::string& dir) const {
  for (const OutputFile& f : files_) WriteFileBytes(dir + "/" + f.name, *f.bytes);
}

void WriteFileBytes(const std::string& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out.flush()) throw EngineError(ErrorCode::kIo, path + ": write failed");
}

}  // namespace probebake::engine
