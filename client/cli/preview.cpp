// `probebake preview PROBE [--spec SPEC.json] --out DIR [--server ADDR] [--json]`: a bake whose
// spec has a preview section (docs/runtime.md, "Preview"). The preview is one more output of the
// Bake RPC, not an RPC of its own: it is rendered from the bake's own outputs inside the same
// job, so it shares the bake's cache key, progress events, cancellation, deadline and atomic
// output folder, and the manifest links it like every other output (a separate Preview RPC
// would have to re-send or re-bake the outputs it lights the spheres with). So this command
// only adds "preview": {} to the spec (or, without --spec, uses kDefaultPreviewSpec: the same
// default as `probebaked preview`) and runs `probebake bake` with it.
#include "cli/preview.h"

#include <google/protobuf/util/json_util.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli/exit_codes.h"
#include "probebake/v1/spec.pb.h"

namespace probebake::cli {

namespace {

// Same text as service/preview_command.h kDefaultPreviewSpec (the client does not link the
// server library).
constexpr const char* kDefaultPreviewSpec = R"({
  "irradiance": {"size": 32},
  "sh": {"order": 3},
  "specular": {"lobe": "ggx", "size": 128,
               "levels": [{"roughness": 0.0}, {"roughness": 0.25, "size": 64},
                          {"roughness": 0.4, "size": 32}, {"roughness": 0.55, "size": 16},
                          {"roughness": 0.7, "size": 16}, {"roughness": 0.85, "size": 8},
                          {"roughness": 1.0, "size": 8}]},
  "preview": {}
})";

}  // namespace

int RunPreview(const CommonOptions& common, const BakeOptions& options,
               InterruptWatcher& interrupt) {
  std::string text = kDefaultPreviewSpec;
  if (!options.spec.empty()) {
    std::ifstream in(options.spec);
    if (!in) {
      std::fprintf(stderr, "probebake: error [io]: %s: cannot open spec\n", options.spec.c_str());
      return kExitBadInput;
    }
    std::ostringstream s;
    s << in.rdbuf();
    text = s.str();
  }
  v1::BakeSpec spec;
  google::protobuf::util::JsonParseOptions parse;
  parse.ignore_unknown_fields = false;
  if (const auto s = google::protobuf::util::JsonStringToMessage(text, &spec, parse); !s.ok()) {
    std::fprintf(stderr, "probebake: error [invalid_argument]: %s: spec: %s\n",
                 options.spec.empty() ? "default preview spec" : options.spec.c_str(),
                 std::string(s.message().data(), s.message().size()).c_str());
    return kExitBadInput;
  }
  if (!spec.has_preview()) spec.mutable_preview();
  std::string json;
  google::protobuf::util::JsonPrintOptions print;
  print.preserve_proto_field_names = true;
  (void)google::protobuf::util::MessageToJsonString(spec, &json, print);

  namespace fs = std::filesystem;
  std::string path = (fs::temp_directory_path() / "probebake-preview-XXXXXX").string();
  const int fd = ::mkstemp(path.data());
  if (fd < 0) {
    std::fprintf(stderr, "probebake: error [io]: %s: cannot create the preview spec\n",
                 path.c_str());
    return kExitIo;
  }
  const bool written = ::write(fd, json.data(), json.size()) == static_cast<ssize_t>(json.size());
  ::close(fd);
  int rc = kExitIo;
  if (written) {
    BakeOptions bake = options;
    bake.spec = path;
    rc = RunBake(common, bake, interrupt);
  } else {
    std::fprintf(stderr, "probebake: error [io]: %s: cannot write the preview spec\n",
                 path.c_str());
  }
  std::error_code ec;
  fs::remove(path, ec);
  return rc;
}

}  // namespace probebake::cli
