#include "daemon/serve_config.h"

#include "service/auth.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <fstream>
#include <cctype>
#include <map>
#include <memory>
#include <set>
#include <sstream>

namespace probebake::daemon {

namespace {

// Every key, its member and its help text, in one list for the file and the flags.
template <typename Visitor>
void VisitFields(Visitor&& v) {
  v("listen", &ServeConfig::listen, "Address to serve: HOST:PORT or unix:PATH (repeatable)");
  v("cache_dir", &ServeConfig::cache_dir, "Folder of the on-disk blob store (default: in memory)");
  v("cache_max_bytes", &ServeConfig::cache_max_bytes,
    "Byte cap of the on-disk cache's blobs (least recently used are evicted; 0 = no cap)");
  v("cache_optional", &ServeConfig::cache_optional,
    "Serve from memory, with a warning, when cache_dir cannot be opened");
  v("memory_store_bytes", &ServeConfig::memory_store_bytes, "Capacity of the in-memory blob store");
  v("work_dir", &ServeConfig::work_dir,
    "Unused (bakes stay in memory until they are stored); accepted for older configs");
  v("max_concurrent_bakes", &ServeConfig::max_concurrent_bakes, "Bakes that run at the same time");
  v("threads_per_bake", &ServeConfig::threads_per_bake,
    "Worker threads per bake (0 = the machine's cores)");
  v("max_jobs_per_client", &ServeConfig::max_jobs_per_client,
    "Jobs one client may have queued or running (0 = no limit)");
  v("max_queued_jobs", &ServeConfig::max_queued_jobs,
    "Jobs that may wait besides the running ones");
  v("max_job_seconds", &ServeConfig::max_job_seconds, "Longest a job may take (0 = no limit)");
  v("max_job_bytes", &ServeConfig::max_job_bytes,
    "Largest estimated peak memory of one job in bytes (0 = no limit)");
  v("max_job_work_seconds", &ServeConfig::max_job_work_seconds,
    "Largest estimated work of one job, in seconds of the reference machine (0 = no limit)");
  v("job_retention_seconds", &ServeConfig::job_retention_seconds,
    "How long finished jobs are kept");
  v("max_blob_bytes", &ServeConfig::max_blob_bytes, "Largest upload in bytes");
  v("max_upload_buffer_bytes", &ServeConfig::max_upload_buffer_bytes,
    "Bytes all unfinished uploads may hold together");
  v("max_uploads_per_client", &ServeConfig::max_uploads_per_client,
    "Upload streams one client may have open");
  v("upload_idle_seconds", &ServeConfig::upload_idle_seconds,
    "Longest wait for an upload's next chunk (0 = no limit)");
  v("max_pixels", &ServeConfig::max_pixels, "Largest probe in pixels");
  v("shutdown_grace_seconds", &ServeConfig::shutdown_grace_seconds,
    "Seconds running jobs get on SIGTERM before they are cancelled");
  v("idle_exit_seconds", &ServeConfig::idle_exit_seconds, "Exit after this long idle (0 = never)");
  v("tls_cert_file", &ServeConfig::tls_cert_file,
    "TLS certificate chain (PEM) of the TCP listeners (re-read when it changes)");
  v("tls_key_file", &ServeConfig::tls_key_file, "TLS private key (PEM) of tls_cert_file");
  v("tls_client_ca_file", &ServeConfig::tls_client_ca_file,
    "CA bundle (PEM): require client certificates it signed (mutual TLS)");
  v("auth_tokens_file", &ServeConfig::auth_tokens_file,
    "Bearer tokens of TCP callers: \"<client> <token> [admin]\" per line");
  v("metrics_listen", &ServeConfig::metrics_listen,
    "HOST:PORT for Prometheus /metrics (default off)");
  v("log_format", &ServeConfig::log_format, "Log lines as \"text\" or \"json\"");
  v("log_level", &ServeConfig::log_level, "debug, info, warn or error");
  v("ready_file", &ServeConfig::ready_file, "Write the bound addresses here as JSON once serving");
  v("no_opencl", &ServeConfig::no_opencl, "Bake on the CPU reference only");
  v("cl_platform", &ServeConfig::cl_platform, "OpenCL platform (name part or index)");
  v("cl_device", &ServeConfig::cl_device, "OpenCL device (name part or index)");
  v("cl_cache_dir", &ServeConfig::cl_cache_dir, "PoCL kernel cache directory");
  v("redis", &ServeConfig::redis,
    "Shared cache tier: Redis at unix:PATH or HOST:PORT (needs cache_dir; default none)");
  v("redis_max_blob_bytes", &ServeConfig::redis_max_blob_bytes,
    "Results with a larger blob stay in the local tier");
  v("redis_queue", &ServeConfig::redis_queue,
    "Results waiting to be written to Redis (more are dropped and counted)");
  v("redis_timeout_ms", &ServeConfig::redis_timeout_ms, "Redis connect and command timeout");
  v("redis_ttl_seconds", &ServeConfig::redis_ttl_seconds,
    "Expiry of the keys written to Redis (0 = never)");
  v("redis_lease_seconds", &ServeConfig::redis_lease_seconds,
    "Expiry of a bake's single-flight lease in Redis, renewed while it runs (0 = no single flight)");
}

// "--max-queued-jobs" for "max_queued_jobs"; the cache folder is also --cache (CONVENTIONS.md).
std::string FlagName(const char* key) {
  std::string s = std::string("--") + key;
  std::replace(s.begin(), s.end(), '_', '-');
  if (s == "--cache-dir") s = "--cache,--cache-dir";
  return s;
}

[[noreturn]] void Bad(const std::string& source, const std::string& key, const std::string& what) {
  throw ConfigError(source + ": " + key + ": " + what);
}

template <typename T>
void FromJson(const nlohmann::json& v, T& out, const std::string& source, const std::string& key) {
  if constexpr (std::is_same_v<T, std::string>) {
    if (!v.is_string()) Bad(source, key, "expected a string, got " + v.dump());
    out = v.get<std::string>();
  } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
    if (v.is_string()) {
      out = {v.get<std::string>()};
      return;
    }
    if (!v.is_array())
      Bad(source, key, "expected a string or an array of strings, got " + v.dump());
    out.clear();
    for (const auto& e : v) {
      if (!e.is_string()) Bad(source, key, "expected strings, got " + e.dump());
      out.push_back(e.get<std::string>());
    }
  } else if constexpr (std::is_same_v<T, bool>) {
    if (!v.is_boolean()) Bad(source, key, "expected true or false, got " + v.dump());
    out = v.get<bool>();
  } else if constexpr (std::is_same_v<T, double>) {
    if (!v.is_number()) Bad(source, key, "expected a number, got " + v.dump());
    out = v.get<double>();
  } else if constexpr (std::is_unsigned_v<T>) {
    if (!v.is_number_unsigned() || v.get<std::uint64_t>() > std::numeric_limits<T>::max()) {
      Bad(source, key,
          "expected an integer in [0, " + std::to_string(std::numeric_limits<T>::max()) +
              "], got " + v.dump());
    }
    out = v.get<T>();
  } else {
    static_assert(std::is_same_v<T, std::int64_t>);
    if (!v.is_number_integer()) Bad(source, key, "expected an integer, got " + v.dump());
    out = v.get<std::int64_t>();
  }
}

}  // namespace

void ApplyConfigJson(const nlohmann::json& json, ServeConfig& config, const std::string& source) {
  if (!json.is_object()) throw ConfigError(source + ": expected a JSON object");
  std::set<std::string> known;
  VisitFields([&](const char* key, auto member, const char*) {
    known.insert(key);
    if (json.contains(key)) FromJson(json.at(key), config.*member, source, key);
  });
  for (const auto& [key, value] : json.items()) {
    if (!known.contains(key)) {
      std::string names;
      for (const std::string& k : known) names += (names.empty() ? "" : ", ") + k;
      Bad(source, key, "unknown key (known keys: " + names + ")");
    }
  }
}

void ApplyConfigFile(const std::string& path, ServeConfig& config) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open the config file");
  std::stringstream text;
  text << in.rdbuf();
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(text.str());
  } catch (const nlohmann::json::parse_error& e) {
    throw ConfigError(path + ": not valid JSON: " + e.what());
  }
  ApplyConfigJson(json, config, path);
}

std::string EnvironmentName(const std::string& key) {
  std::string name = "PROBEBAKED_" + key;
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::toupper(ch)); });
  return name;
}

void ApplyConfigEnvironment(ServeConfig& config, const char* const* environment) {
  std::map<std::string, std::string> vars;
  for (const char* const* e = environment; e && *e; ++e) {
    const std::string entry = *e;
    const std::size_t eq = entry.find('=');
    if (eq == std::string::npos || entry.rfind("PROBEBAKED_", 0) != 0) continue;
    vars[entry.substr(0, eq)] = entry.substr(eq + 1);
  }
  std::set<std::string> known;
  VisitFields([&](const char* key, auto member, const char*) {
    const std::string name = EnvironmentName(key);
    known.insert(name);
    const auto it = vars.find(name);
    if (it == vars.end()) return;
    using T = std::remove_reference_t<decltype(config.*member)>;
    const std::string source = "environment " + name;
    nlohmann::json value;
    if constexpr (std::is_same_v<T, std::string>) {
      value = it->second;
    } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
      // A list is comma-separated: "127.0.0.1:7070,unix:/run/probebaked.sock".
      value = nlohmann::json::array();
      std::size_t start = 0;
      while (start <= it->second.size()) {
        const std::size_t end = std::min(it->second.find(',', start), it->second.size());
        if (end > start) value.push_back(it->second.substr(start, end - start));
        start = end + 1;
      }
    } else {
      // Numbers and true/false are read as JSON scalars, then checked like a file's values.
      value = nlohmann::json::parse(it->second, nullptr, /*allow_exceptions=*/false);
      if (value.is_discarded() || value.is_structured()) {
        Bad(source, key, "\"" + it->second + "\" is not a " +
                             (std::is_same_v<T, bool> ? "boolean (true or false)" : "number"));
      }
    }
    FromJson(value, config.*member, source, key);
  });
  for (const auto& [name, value] : vars) {
    if (!known.contains(name)) {
      throw ConfigError("environment: " + name +
                        ": unknown variable (each config key KEY is PROBEBAKED_KEY, e.g. "
                        "PROBEBAKED_CACHE_DIR)");
    }
  }
}

void CheckConfig(const ServeConfig& c) {
  const std::string s = "config";
  if (c.max_concurrent_bakes < 1 || c.max_concurrent_bakes > 256) {
    Bad(s, "max_concurrent_bakes", std::to_string(c.max_concurrent_bakes) + " is outside [1, 256]");
  }
  if (c.threads_per_bake > 1024) Bad(s, "threads_per_bake", "more than 1024");
  if (c.max_queued_jobs > 100000) Bad(s, "max_queued_jobs", "more than 100000");
  if (c.memory_store_bytes < 1) Bad(s, "memory_store_bytes", "must be at least 1");
  if (c.max_blob_bytes < 1) Bad(s, "max_blob_bytes", "must be at least 1");
  if (c.max_upload_buffer_bytes < 1) Bad(s, "max_upload_buffer_bytes", "must be at least 1");
  if (c.max_uploads_per_client < 1) Bad(s, "max_uploads_per_client", "must be at least 1");
  if (c.max_pixels < 1) Bad(s, "max_pixels", "must be at least 1");
  if (c.max_job_bytes < 0) Bad(s, "max_job_bytes", "must not be negative");
  for (const auto& [key, v] : {std::pair{"max_job_seconds", c.max_job_seconds},
                               {"job_retention_seconds", c.job_retention_seconds},
                               {"max_job_work_seconds", c.max_job_work_seconds},
                               {"upload_idle_seconds", c.upload_idle_seconds},
                               {"shutdown_grace_seconds", c.shutdown_grace_seconds},
                               {"idle_exit_seconds", c.idle_exit_seconds},
                               {"redis_lease_seconds", c.redis_lease_seconds}}) {
    if (!(v >= 0 && v <= 1e7)) Bad(s, key, std::to_string(v) + " is outside [0, 1e7] seconds");
  }
  if (c.log_format != "text" && c.log_format != "json") {
    Bad(s, "log_format", "\"" + c.log_format + "\" is not \"text\" or \"json\"");
  }
  if (c.log_level != "debug" && c.log_level != "info" && c.log_level != "warn" &&
      c.log_level != "error") {
    Bad(s, "log_level", "\"" + c.log_level + "\" is not debug, info, warn or error");
  }
  for (const std::string& a : c.listen) {
    if (a.empty()) Bad(s, "listen", "an empty address");
  }
  if (!c.redis.empty()) {
    if (c.cache_dir.empty()) Bad(s, "redis", "the shared tier needs a local tier: set cache_dir");
    if (c.redis.rfind("unix:", 0) == 0 ? c.redis.size() == 5
                                       : c.redis.rfind(':') == std::string::npos) {
      Bad(s, "redis", "\"" + c.redis + "\" is not unix:PATH or HOST:PORT");
    }
  }
  if (c.tls_cert_file.empty() != c.tls_key_file.empty())
    Bad(s, c.tls_cert_file.empty() ? "tls_cert_file" : "tls_key_file",
        "tls_cert_file and tls_key_file go together");
  if (!c.tls_client_ca_file.empty() && c.tls_cert_file.empty())
    Bad(s, "tls_client_ca_file", "mutual TLS needs tls_cert_file and tls_key_file");
  for (const auto& [key, path] : {std::pair{"tls_cert_file", c.tls_cert_file},
                                  {"tls_key_file", c.tls_key_file},
                                  {"tls_client_ca_file", c.tls_client_ca_file},
                                  {"auth_tokens_file", c.auth_tokens_file}}) {
    if (!path.empty() && !std::ifstream(path)) Bad(s, key, "cannot read \"" + path + "\"");
  }
  if (!c.auth_tokens_file.empty()) {
    try {
      service::TokenTable tokens(c.auth_tokens_file);  // a malformed line is an error here
    } catch (const std::runtime_error& e) {
      Bad(s, "auth_tokens_file", e.what());
    }
  }
  if (c.redis_max_blob_bytes < 0) Bad(s, "redis_max_blob_bytes", "must not be negative");
  if (c.redis_queue < 1 || c.redis_queue > 100000) {
    Bad(s, "redis_queue", std::to_string(c.redis_queue) + " is outside [1, 100000]");
  }
  if (!c.redis.empty() && c.redis_lease_seconds > 0 &&
      c.redis_lease_seconds * 1000 < 3.0 * c.redis_timeout_ms) {
    Bad(s, "redis_lease_seconds",
        "must be 0 or at least three times redis_timeout_ms (a renewal is sent every third of it)");
  }
  if (c.redis_timeout_ms < 1 || c.redis_timeout_ms > 60000) {
    Bad(s, "redis_timeout_ms", std::to_string(c.redis_timeout_ms) + " is outside [1, 60000]");
  }
}

std::function<void(ServeConfig&)> AddServeFlags(CLI::App& command) {
  auto flags = std::make_shared<ServeConfig>();
  auto options = std::make_shared<std::vector<std::function<void(ServeConfig&)>>>();
  VisitFields([&](const char* key, auto member, const char* help) {
    CLI::Option* opt = nullptr;
    if constexpr (std::is_same_v<std::remove_reference_t<decltype((*flags).*member)>, bool>) {
      opt = command.add_flag(FlagName(key), (*flags).*member, help);
    } else {
      opt = command.add_option(FlagName(key), (*flags).*member, help);
    }
    options->push_back([opt, flags, member](ServeConfig& c) {
      if (opt->count() > 0) c.*member = (*flags).*member;
    });
  });
  return [options](ServeConfig& c) {
    for (const auto& apply : *options) apply(c);
  };
}

}  // namespace probebake::daemon
