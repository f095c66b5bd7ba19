// `probebake bake --batch`: the batch file (proto BatchSpec, batch.proto) read with protobuf's JSON
// mapping; the spec's own checks are the server's (a bad spec fails every probe with its reason).
#include "cli/batch.h"

#include <google/protobuf/util/json_util.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "cli/exit_codes.h"
#include "probebake/v1/batch.pb.h"

namespace probebake::cli {

namespace fs = std::filesystem;

namespace {

bool ValidName(const std::string& n) {
  if (n.empty() || n.size() > 128 || n[0] == '.' || n == "batch.json") return false;
  for (char c : n) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

int Usage(const std::string& what) {
  std::fprintf(stderr, "probebake: error [INVALID_ARGUMENT]: %s\n", what.c_str());
  return kExitBadInput;
}

bool ReadText(const std::string& path, std::string* out) {
  std::ifstream in(path);
  if (!in) return false;
  std::ostringstream s;
  s << in.rdbuf();
  *out = s.str();
  return true;
}

nlohmann::json Triple(const google::protobuf::RepeatedField<double>& v) {
  return nlohmann::json::array({v[0], v[1], v[2]});
}

void Emit(bool json, const nlohmann::json& e) {
  if (!json) return;
  std::printf("%s\n", e.dump().c_str());
  std::fflush(stdout);
}

}  // namespace

int RunBatch(const CommonOptions& common, const std::string& batch_path, const std::string& out,
             double timeout_seconds, InterruptWatcher& interrupt) {
  std::string text;
  if (!ReadText(batch_path, &text)) return Usage(batch_path + ": cannot open the batch file");
  v1::BatchSpec batch;
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  if (const auto s = google::protobuf::util::JsonStringToMessage(text, &batch, options); !s.ok()) {
    return Usage(batch_path + ": batch: " + std::string(s.message().data(), s.message().size()));
  }
  const fs::path base = fs::path(batch_path).parent_path();
  const auto resolve = [&base](const std::string& p) {
    return fs::path(p).is_absolute() || base.empty() ? p : (base / p).string();
  };
  if (batch.has_spec() == !batch.spec_file().empty()) {
    return Usage(batch_path + ": spec: give exactly one of \"spec\" (inline) and \"spec_file\"");
  }
  v1::BakeSpec spec = batch.spec();
  if (!batch.spec_file().empty()) {
    std::string spec_text;
    if (!ReadText(resolve(batch.spec_file()), &spec_text)) {
      return Usage(batch_path + ": spec_file: " + batch.spec_file() + ": cannot open");
    }
    if (const auto s = google::protobuf::util::JsonStringToMessage(spec_text, &spec, options);
        !s.ok()) {
      return Usage(batch_path + ": spec_file: " + batch.spec_file() +
                   ": spec: " + std::string(s.message().data(), s.message().size()));
    }
  }
  if (batch.probes_size() < 1 || batch.probes_size() > 10000) {
    return Usage(batch_path + ": probes: give 1 to 10000");
  }
  std::set<std::string> names;
  for (int i = 0; i < batch.probes_size(); ++i) {
    const v1::BatchProbe& p = batch.probes(i);
    const std::string f = batch_path + ": probes[" + std::to_string(i) + "]";
    if (!ValidName(p.name())) {
      return Usage(f + ".name: \"" + p.name() +
                   "\" is not 1..128 characters of [A-Za-z0-9._-] not starting with '.'");
    }
    if (!names.insert(p.name()).second)
      return Usage(f + ".name: \"" + p.name() + "\" is used twice");
    if (p.file().empty()) return Usage(f + ".file: missing");
    if (!p.position().empty() && p.position_size() != 3)
      return Usage(f + ".position: give x, y, z");
    if (p.has_influence_box()) {
      const auto& b = p.influence_box();
      if (b.min_size() != 3 || b.max_size() != 3)
        return Usage(f + ".influence_box: give min and max as x, y, z");
      for (int k = 0; k < 3; ++k)
        if (!(b.min(k) <= b.max(k))) return Usage(f + ".influence_box: min is above max");
    }
    if (p.has_blend_zone() && !(std::isfinite(p.blend_zone()) && p.blend_zone() >= 0.0)) {
      return Usage(f + ".blend_zone: must be a finite distance >= 0");
    }
  }
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) {
    std::fprintf(stderr, "probebake: error [io]: %s: cannot create: %s\n", out.c_str(),
                 ec.message().c_str());
    return kExitIo;
  }

  nlohmann::json probes = nlohmann::json::array();
  int ok = 0, failed = 0, first_failure = kExitOk;
  for (const v1::BatchProbe& p : batch.probes()) {
    nlohmann::json r = {{"name", p.name()}, {"file", resolve(p.file())}};
    if (!p.position().empty()) r["position"] = Triple(p.position());
    if (p.has_influence_box()) {
      r["influence_box"] = {{"min", Triple(p.influence_box().min())},
                            {"max", Triple(p.influence_box().max())}};
    }
    if (p.has_blend_zone()) r["blend_zone"] = p.blend_zone();
    if (interrupt.interrupted()) {
      r["status"] = "skipped";
      probes.push_back(r);
      continue;
    }
    Emit(common.json, {{"event", "probe_started"}, {"probe", p.name()}});
    if (!common.json && !common.quiet) std::fprintf(stderr, "probebake: [%s]\n", p.name().c_str());
    BakeOptions bake;
    bake.probe = resolve(p.file());
    bake.out = (fs::path(out) / p.name()).string();
    bake.timeout_seconds = timeout_seconds;
    const BakeOutcome o = BakeWithSpec(common, bake, spec, interrupt);
    if (o.exit_code == kExitOk) {
      ++ok;
      r["status"] = "ok";
      r["key"] = o.key;
      r["cache_hit"] = o.cache_hit;
      r["manifest"] = p.name() + "/manifest.json";
      Emit(common.json, {{"event", "probe_done"},
                         {"probe", p.name()},
                         {"key", o.key},
                         {"cache_hit", o.cache_hit}});
    } else {
      ++failed;
      if (first_failure == kExitOk) first_failure = o.exit_code;
      r["status"] = "failed";
      r["error"] = {{"code", o.code_name}, {"message", o.message}, {"exit_code", o.exit_code}};
      Emit(common.json, {{"event", "probe_failed"},
                         {"probe", p.name()},
                         {"code", o.code_name},
                         {"message", o.message}});
    }
    probes.push_back(r);
  }
  std::string spec_json;
  google::protobuf::util::JsonPrintOptions print;
  print.preserve_proto_field_names = true;
  (void)google::protobuf::util::MessageToJsonString(spec, &spec_json, print);
  const int skipped = static_cast<int>(probes.size()) - ok - failed;
  nlohmann::json report = {{"schema", "probebake.batch/1"},
                           {"batch", fs::absolute(batch_path).lexically_normal().string()},
                           {"spec", nlohmann::json::parse(spec_json)},
                           {"probes", probes},
                           {"succeeded", ok},
                           {"failed", failed},
                           {"skipped", skipped}};
  const fs::path final_path = fs::path(out) / "batch.json";
  const fs::path tmp_path = fs::path(out) / ".batch.json.tmp";
  {
    std::ofstream f(tmp_path);
    f << report.dump(2) << "\n";
    if (!f.flush()) {
      std::fprintf(stderr, "probebake: error [io]: %s: cannot write\n", tmp_path.string().c_str());
      return kExitIo;
    }
  }
  fs::rename(tmp_path, final_path, ec);
  if (ec) {
    std::fprintf(stderr, "probebake: error [io]: %s: %s\n", final_path.string().c_str(),
                 ec.message().c_str());
    return kExitIo;
  }
  int rc = failed == 0 ? kExitOk : ok == 0 ? first_failure : kExitPartialBatch;
  if (interrupt.interrupted()) rc = kExitCancelled;
  Emit(common.json, {{"event", "batch_done"},
                     {"succeeded", ok},
                     {"failed", failed},
                     {"skipped", skipped},
                     {"report", fs::absolute(final_path).lexically_normal().string()},
                     {"exit_code", rc}});
  if (!common.json)
    std::printf("%s\n", fs::absolute(final_path).lexically_normal().string().c_str());
  return rc;
}

}  // namespace probebake::cli
