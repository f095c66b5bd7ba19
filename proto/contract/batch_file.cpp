#include "contract/batch_file.h"

#include <google/protobuf/util/json_util.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "contract/spec_json.h"

namespace probebake::contract {

namespace fs = std::filesystem;

namespace {

[[noreturn]] void Fail(const std::string& field, const std::string& what) {
  throw BadInputError(field + ": " + what);
}

std::string ReadText(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw BadInputError(std::string("cannot open ") + what);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

nlohmann::json Triple(const std::string& field, const google::protobuf::RepeatedField<double>& v) {
  if (v.size() != 3)
    Fail(field, "give three numbers x, y, z (got " + std::to_string(v.size()) + ")");
  for (double x : v)
    if (!std::isfinite(x)) Fail(field, "every value must be finite");
  return {v[0], v[1], v[2]};
}

}  // namespace

bool ValidBatchProbeName(const std::string& n) {
  if (n.empty() || n.size() > 128 || n[0] == '.' || n == "batch.json") return false;
  for (char c : n) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

LoadedBatch LoadBatchFile(const std::string& path) {
  const std::string text = ReadText(path, "the batch file");
  v1::BatchSpec batch;
  ParseJsonStrictly(text, batch, "batch");
  const fs::path base = fs::path(path).parent_path();
  const auto resolve = [&base](const std::string& p) {
    return fs::path(p).is_absolute() || base.empty() ? p : (base / p).string();
  };
  LoadedBatch out;
  if (batch.has_spec() == !batch.spec_file().empty()) {
    Fail("spec", "give exactly one of \"spec\" (inline) and \"spec_file\"");
  }
  if (batch.has_spec()) {
    out.spec = batch.spec();
  } else {
    try {
      out.spec = ParseSpecJson(ReadText(resolve(batch.spec_file()), "the spec"));
    } catch (const BadInputError& e) {
      throw BadInputError("spec_file: " + batch.spec_file() + ": " + e.what());
    }
  }
  out.spec_json = SpecToJson(out.spec);
  if (batch.probes_size() < 1 || batch.probes_size() > kMaxBatchProbes) {
    Fail("probes", std::to_string(batch.probes_size()) + " probes; give 1 to " +
                       std::to_string(kMaxBatchProbes));
  }
  std::set<std::string> names;
  for (int i = 0; i < batch.probes_size(); ++i) {
    const v1::BatchProbe& p = batch.probes(i);
    const std::string f = "probes[" + std::to_string(i) + "]";
    if (!ValidBatchProbeName(p.name())) {
      Fail(f + ".name", "\"" + p.name() +
                            "\" is not 1..128 characters of [A-Za-z0-9._-] not "
                            "starting with '.' (nor \"batch.json\", the report's name)");
    }
    if (!names.insert(p.name()).second) Fail(f + ".name", "\"" + p.name() + "\" is used twice");
    if (p.file().empty()) Fail(f + ".file", "missing");
    BatchProbeEntry e;
    e.name = p.name();
    e.file = resolve(p.file());
    e.placement = nlohmann::json::object();
    if (!p.position().empty()) e.placement["position"] = Triple(f + ".position", p.position());
    if (p.has_influence_box()) {
      const nlohmann::json lo = Triple(f + ".influence_box.min", p.influence_box().min());
      const nlohmann::json hi = Triple(f + ".influence_box.max", p.influence_box().max());
      for (int k = 0; k < 3; ++k) {
        if (lo[k].get<double>() > hi[k].get<double>()) {
          Fail(f + ".influence_box", "min is above max on axis " + std::string(1, "xyz"[k]));
        }
      }
      e.placement["influence_box"] = {{"min", lo}, {"max", hi}};
    }
    if (p.has_blend_zone()) {
      if (!std::isfinite(p.blend_zone()) || p.blend_zone() < 0.0) {
        Fail(f + ".blend_zone", "must be a finite distance >= 0");
      }
      e.placement["blend_zone"] = p.blend_zone();
    }
    out.probes.push_back(std::move(e));
  }
  return out;
}

}  // namespace probebake::contract
