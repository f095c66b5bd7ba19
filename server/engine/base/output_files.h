// A bake's output files in memory: each file's name, bytes and SHA-256, the digest computed once,
// when the file is added. The engine fills one; the edges (the commands, the daemon's result
// cache) publish it as a folder or store it as blobs without reading anything back.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace probebake::engine {

struct OutputFile {
  std::string name;                          // file name inside the output folder
  std::shared_ptr<const std::string> bytes;  // never null
  std::string sha256;                        // hex SHA-256 of *bytes
};

class OutputFiles {
 public:
  // Adds a file (kept in name order). Throws EngineError(kInternal) when `name` is there already
  // or is not a plain file name.
  const OutputFile& Add(std::string name, std::string bytes);
  const std::vector<OutputFile>& files() const { return files_; }
  const OutputFile* Find(std::string_view name) const;
  // Writes every file into `dir`, which must exist. Throws EngineError(kIo).
  void WriteTo(const std::string& dir) const;

 private:
  std::vector<OutputFile> files_;
};

// Writes `bytes` to `path` (created or truncated). Throws EngineError(kIo).
void WriteFileBytes(const std::string& path, std::string_view bytes);

}  // namespace probebake::engine
