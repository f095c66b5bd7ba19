// Structured logs: one line per event, either "TIME LEVEL message key=value ..." or one JSON object
// per line ({"ts": ..., "level": ..., "msg": ..., fields...}) for log collectors. Thread-safe.
#pragma once

#include <cstdio>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string_view>

namespace probebake::service {

class Logger {
 public:
  enum class Format { kText, kJson };
  enum class Level { kDebug = 0, kInfo = 1, kWarn = 2, kError = 3 };

  // Writes to `out` (not owned; stderr by default) lines at `min_level` and above.
  Logger(Format format, Level min_level, std::FILE* out = stderr);

  void Log(Level level, std::string_view message,
           const nlohmann::json& fields = nlohmann::json::object());
  void Debug(std::string_view m, const nlohmann::json& f = nlohmann::json::object()) {
    Log(Level::kDebug, m, f);
  }
  void Info(std::string_view m, const nlohmann::json& f = nlohmann::json::object()) {
    Log(Level::kInfo, m, f);
  }
  void Warn(std::string_view m, const nlohmann::json& f = nlohmann::json::object()) {
    Log(Level::kWarn, m, f);
  }
  void Error(std::string_view m, const nlohmann::json& f = nlohmann::json::object()) {
    Log(Level::kError, m, f);
  }

  // "debug", "info", "warn", "error"; false for anything else.
  static bool ParseLevel(std::string_view name, Level* level);

 private:
  Format format_;
  Level min_level_;
  std::FILE* out_;
  std::mutex mutex_;
};

}  // namespace probebake::service
