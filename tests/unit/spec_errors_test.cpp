// Spec validation at the edge (server/service/spec_convert): every bad spec is EngineError
// kInvalidSpec with a message naming the field path; good specs convert to the documented
// engine values.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "contract/batch_file.h"
#include "contract/spec_json.h"
#include "engine/base/errors.h"
#include "engine/job/job.h"
#include "service/spec_convert.h"

namespace probebake::service {
namespace {

using engine::EngineError;
using engine::ErrorCode;

// Parses and converts; returns the error message (empty if it converted).
std::string SpecError(const std::string& json) {
  try {
    ToEngineJob(ParseSpecJson(json));
  } catch (const EngineError& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidSpec) << e.what();
    return e.what();
  }
  return {};
}

struct BadSpec {
  const char* json;
  std::vector<const char*> must_name;  // substrings the message must hold (field path, value)
};

// One test over every case (each gtest case is its own ctest process, ~0.4 s of start-up).
const std::vector<BadSpec>& BadSpecs() {
  static const std::vector<BadSpec> cases = {
      // unknown fields, at the top and nested (protobuf's JSON parser names them)
      BadSpec{R"({"scene": {"materials": [{"name": "a", "lobe": "bilnn", "shininess": [8]}]}})",
              {"scene.materials[0].lobe: \"bilnn\" is not one of \"ggx\", \"phong\", "
               "\"blinn\"; did you mean \"blinn\"?"}},
      BadSpec{R"({"irradiance": {"size": 8}, "colour": "red"})", {"colour"}},
      BadSpec{R"({"specular": {"lobe": "ggx", "levels": [{"roughness": 0.5}], "foo": 1}})",
              {"specular", "foo"}},
      BadSpec{R"({"specular": {"lobe": "ggx", "levels": [{"roughnes": 0.5}]}})",
              {"specular.levels[0]", "roughnes"}},
      // out of range
      BadSpec{R"({"specular": {"lobe": "ggx", "levels": [{"roughness": 1.5}]}})",
              {"specular.levels[0].roughness", "1.5"}},
      BadSpec{
          R"({"specular": {"lobe": "ggx", "levels": [{"roughness": 0.2}, {"roughness": -0.1}]}})",
          {"specular.levels[1].roughness"}},
      BadSpec{R"({"specular": {"lobe": "phong", "levels": [{"exponent": 2e6}]}})",
              {"specular.levels[0].exponent"}},
      BadSpec{R"({"specular": {"lobe": "ggx", "levels": [{"roughness": 0.5, "size": 0}]}})",
              {"specular.levels[0].size"}},
      BadSpec{R"({"irradiance": {"size": 0}})", {"irradiance.size"}},
      // error budgets: [1e-4, 0.1]
      BadSpec{R"({"irradiance": {"tolerance": 5e-5}})", {"irradiance.tolerance"}},
      BadSpec{R"({"irradiance": {"tolerance": 0.2}})", {"irradiance.tolerance"}},
      BadSpec{R"({"specular": {"lobe": "ggx", "levels": [{"roughness": 0.5}], "tolerance": 0}})",
              {"specular.tolerance"}},
      BadSpec{R"({"specular": {"lobe": "ggx", "levels": [{"roughness": 0.5}], "tolerance": 1}})",
              {"specular.tolerance"}},
      BadSpec{R"({"irradiance": {"size": 5000}})", {"irradiance.size"}},
      BadSpec{R"({"sh": {"order": 0}})", {"sh.order"}},
      BadSpec{R"({"sh": {"order": 9}})", {"sh.order"}},
      BadSpec{R"({"sh": {"order": 3, "window": "box"}})", {"sh.window", "box"}},
      BadSpec{R"({"sh": {}, "input": {"face_size": 0}})", {"input.face_size"}},
      BadSpec{R"({"sh": {}, "input": {"rotation_deg": 400}})", {"input.rotation_deg"}},
      BadSpec{R"({"sh": {}, "input": {"max_value": 0}})", {"input.max_value"}},
      // enumerations
      BadSpec{R"({"specular": {"lobe": "foo", "levels": [{"roughness": 0.5}]}})",
              {"specular.lobe", "foo"}},
      BadSpec{R"({"specular": {"levels": [{"roughness": 0.5}]}})", {"specular.lobe"}},
      BadSpec{R"({"sh": {}, "input": {"layout": "sphere"}})", {"input.layout", "sphere"}},
      BadSpec{R"({"sh": {}, "input": {"sanitize": "fix"}})", {"input.sanitize"}},
      BadSpec{R"({"irradiance": {"profile": "fast"}})", {"irradiance.profile", "fast"}},
      // an unknown name names the closest accepted one when it is close
      BadSpec{R"({"irradiance": {"profile": "hierarchial"}})",
              {"irradiance.profile: \"hierarchial\" is not one of \"reference\", "
               "\"hierarchical\", \"brute_force\"; did you mean \"hierarchical\"?"}},
      BadSpec{R"({"specular": {"lobe": "gxx", "levels": [{"roughness": 0.5}]}})",
              {"specular.lobe: \"gxx\" is not one of \"ggx\", \"phong\", \"blinn\"; did you "
               "mean \"ggx\"?"}},
      BadSpec{R"({"sh": {}, "pixel": "double"})", {"pixel", "double"}},
      // levels missing, empty, too many, or of the wrong kind for the lobe
      BadSpec{R"({"specular": {"lobe": "ggx"}})", {"specular.levels"}},
      BadSpec{R"({"specular": {"lobe": "ggx", "levels": []}})", {"specular.levels"}},
      BadSpec{R"({"specular": {"lobe": "ggx", "levels": [{"roughness": 0.1}, {"roughness": 0.1},
            {"roughness": 0.1}, {"roughness": 0.1}, {"roughness": 0.1}, {"roughness": 0.1},
            {"roughness": 0.1}, {"roughness": 0.1}, {"roughness": 0.1}, {"roughness": 0.1},
            {"roughness": 0.1}, {"roughness": 0.1}, {"roughness": 0.1}, {"roughness": 0.1},
            {"roughness": 0.1}, {"roughness": 0.1}, {"roughness": 0.1}]}})",
              {"specular.levels"}},
      BadSpec{R"({"specular": {"lobe": "phong", "levels": [{"roughness": 0.5}]}})",
              {"specular.levels[0]", "exponent"}},
      BadSpec{R"({"specular": {"lobe": "ggx", "levels": [{"roughness": 0.5, "exponent": 4}]}})",
              {"specular.levels[0]"}},
      // type errors and malformed JSON
      BadSpec{R"({"specular": {"lobe": "ggx", "levels": [{"roughness": "high"}]}})",
              {"specular.levels[0].roughness"}},
      BadSpec{R"({"irradiance": {"size": 8})", {"spec"}},
      // strict JSON: protobuf's parser alone reads "32" as 32 and ignores a trailing comma
      BadSpec{R"({"irradiance": {"size": "32"}})",
              {"spec: irradiance.size: a number is expected, not a string (\"32\")"}},
      BadSpec{R"({"specular": {"lobe": "ggx", "levels": [{"roughness": "0.5"}]}})",
              {"specular.levels[0].roughness: a number is expected"}},
      BadSpec{R"({"sh": {}, "pixel": 16})", {"pixel: a string is expected, not a number"}},
      BadSpec{R"({"specular": {"lobe": "ggx", "levels": {"roughness": 0.5}}})",
              {"specular.levels: a list is expected, not an object"}},
      BadSpec{R"({"specular": {"lobe": "ggx", "levels": [0.5]}})",
              {"specular.levels[0]: an object is expected, not a number"}},
      BadSpec{R"({"preview": {"ao_row": "yes"}, "specular": {"lobe": "ggx",
              "levels": [{"roughness": 0.5}]}})",
              {"preview.ao_row: true or false is expected"}},
      BadSpec{R"({"irradiance": {"size": 8,}})", {"spec: irradiance: not valid JSON", "line 1"}},
      BadSpec{"{\"sh\": {\"order\": 3},\n \"pixel\": \"half\",\n}", {"not valid JSON at line 3"}},
      BadSpec{R"({"sh": {"order": 3} /* bands */})", {"not valid JSON"}},
      BadSpec{R"([{"sh": {}}])", {"spec: a JSON object is expected"}},
      BadSpec{"null", {"spec: a JSON object is expected, not null"}},
      BadSpec{R"({"specular": {"lobe": "ggx", "levels": [null]}})",
              {"spec: specular.levels[0]: an object is expected, not null"}},
      // a number beyond a double's range is no JSON number (nlohmann's out_of_range 406); the
      // column is that of the last character read, as for syntax errors
      BadSpec{"{\"irradiance\": {\"size\": 8,\n \"tolerance\": 1e999}}",
              {"spec: irradiance: not valid JSON at line 2, column 19 (number overflow parsing "
               "'1e999')"}},
      // one field under its two names: protobuf's parser would keep the last one silently
      BadSpec{R"({"specular": {"lobe": "ggx", "lod_mapping": "fixed", "lodMapping": "fixed"}})",
              {"spec: specular.lod_mapping: the field is given twice (lodMapping and "
               "lod_mapping)"}},
      // an unknown field names the closest known one of its message, when it is close
      BadSpec{R"({"irradiance": {"szie": 8}})",
              {"spec: irradiance.szie: unknown field; did you mean \"size\"?"}},
      BadSpec{R"({"specular": {"lobe": "ggx", "levels": [{"roughnes": 0.5}]}})",
              {"specular.levels[0].roughnes: unknown field; did you mean \"roughness\"?"}},
      BadSpec{R"({"scene": {"materials": [{"name": "a", "lobe": "ggx", "roughness": [0.5]}],
              "errror_budget": 0.1}})",
              {"scene.errror_budget: unknown field; did you mean \"error_budget\"?"}},
      BadSpec{R"({"scene": {"materials": [{"name": "a", "lobe": "bilnn", "shininess": [8]}]}})",
              {"scene.materials[0].lobe: \"bilnn\" is not one of \"ggx\", \"phong\", "
               "\"blinn\"; did you mean \"blinn\"?"}},
      BadSpec{R"({"irradiance": {"size": 8}, "colour": "red"})",
              {"spec: colour: unknown field (the fields here: input, irradiance"}},
      // nothing asked for
      BadSpec{R"({})", {"spec"}}, BadSpec{R"({"input": {"layout": "auto"}})", {"spec"}},
      // compressed container formats (docs/containers.md): ASTC is KTX2-only
      BadSpec{R"({"sh": {}, "outputs": {"ktx2_format": "bc7"}})", {"outputs.ktx2_format", "bc7"}},
      BadSpec{R"({"sh": {}, "outputs": {"dds_format": "astc_4x4_hdr"}})", {"outputs.dds_format"}},
      BadSpec{R"({"sh": {}, "outputs": {"ktx2_supercompression": "zlib"}})",
              {"outputs.ktx2_supercompression", "zlib"}},
      // a key given twice: protobuf's parser would keep the last one silently
      BadSpec{R"({"irradiance": {"size": 8, "size": 1024}})", {"irradiance.size", "twice"}},
      BadSpec{R"({"sh": {}, "sh": {"order": 8}})", {"spec: sh", "twice"}},
      BadSpec{R"({"specular": {"lobe": "ggx", "levels": [{"roughness": 0.5, "roughness": 0.1}]}})",
              {"specular.levels[].roughness", "twice"}}};
  return cases;
}

TEST(SpecErrors, NameTheField) {
  for (const BadSpec& c : BadSpecs()) {
    const std::string msg = SpecError(c.json);
    EXPECT_FALSE(msg.empty()) << "accepted: " << c.json;
    for (const char* part : c.must_name)
      EXPECT_NE(msg.find(part), std::string::npos) << c.json << " -> " << msg;
  }
}

// What strict reading still accepts: 64-bit integers as numbers or decimal strings (proto3's JSON
// form of them), the fields' JSON names, and null for a field's default.
TEST(SpecErrors, StrictReadingKeepsProto3Forms) {
  for (const char* budget : {"4194304", "\"4194304\""}) {
    const engine::Job job = ToEngineJob(ParseSpecJson(
        std::string(R"({"scene": {"materials": [{"name": "a", "lobe": "ggx", "roughness": [0.5]}],
                    "memory_budget_bytes": )") +
        budget + "}}"));
    ASSERT_TRUE(job.scene);
    EXPECT_EQ(job.scene->memory_budget_bytes, 4194304) << budget;
  }
  EXPECT_EQ(SpecError(R"({"scene": {"materials": [{"name": "a", "lobe": "ggx", "roughness": [0.5]}],
                      "memory_budget_bytes": true}})")
                .rfind("spec: scene.memory_budget_bytes: an integer (a number or a decimal string) "
                       "is expected",
                       0),
            0u);
  const engine::Job camel = ToEngineJob(ParseSpecJson(R"({"sh": {}, "input": {"faceSize": 64}})"));
  EXPECT_EQ(camel.input.face_size, 64);
  const engine::Job null = ToEngineJob(ParseSpecJson(R"({"sh": {"order": null}})"));
  EXPECT_EQ(null.sh->order, engine::kDefaultShOrder);
}

// The duplicate-key check (both the spec and the batch file use it) names the key's path.
TEST(SpecErrors, DuplicateKeyPaths) {
  EXPECT_EQ(contract::FirstDuplicateKey(R"({"a": 1, "b": {"c": 1, "c": 2}})"), "b.c");
  EXPECT_EQ(contract::FirstDuplicateKey(R"({"p": [{"n": 1}, {"n": 2, "f": 1, "f": 2}]})"), "p[].f");
  EXPECT_EQ(contract::FirstDuplicateKey(R"({"a": 1, "a": 2})"), "a");
  // The same key in different objects is fine; text that does not parse is left to the parser.
  EXPECT_FALSE(contract::FirstDuplicateKey(R"({"a": {"x": 1}, "b": {"x": 1}})").has_value());
  EXPECT_FALSE(contract::FirstDuplicateKey(R"({"a": )").has_value());
}

// Nesting beyond contract::kMaxJsonDepth is refused where it passes the limit, before the rest
// of the text is read (a file of 100k nested lists would otherwise take seconds and gigabytes).
TEST(SpecErrors, DeepNestingIsRefused) {
  const std::size_t depth = 100000;
  const std::string deep =
      R"({"scene": {"materials": )" + std::string(depth, '[') + std::string(depth, ']') + "}}";
  // Levels 1 to 3 are the top object, scene and materials; the lists inside fill the rest.
  std::string path = "scene.materials";
  for (std::size_t level = 4; level <= contract::kMaxJsonDepth; ++level) path += "[]";
  EXPECT_EQ(SpecError(deep), "spec: " + path + ": nested deeper than 32 levels");
  // The deepest nesting allowed reads (and is then refused for what it holds, not its depth).
  const std::string at_limit =
      std::string(contract::kMaxJsonDepth - 1, '[') + std::string(contract::kMaxJsonDepth - 1, ']');
  const std::string inner = R"({"scene": )" + at_limit + "}";
  EXPECT_EQ(SpecError(inner).find("nested deeper"), std::string::npos) << SpecError(inner);
}

// The batch file is read by the same strict parser (proto/contract/batch_file.cpp).
TEST(SpecErrors, BatchFileNumberOutOfRange) {
  const std::filesystem::path file = std::filesystem::temp_directory_path() /
                                     ("spec_errors_batch_" + std::to_string(::getpid()) + ".json");
  std::ofstream(file) << R"({"spec": {"sh": {}}, "probes": [{"name": "a", "file": "a.exr",
      "position": [0, 1e999, 0]}]})";
  std::string msg;
  try {
    contract::LoadBatchFile(file.string());
  } catch (const contract::BadInputError& e) {
    msg = e.what();
  }
  std::filesystem::remove(file);
  EXPECT_NE(msg.find("batch: probes[].position: not valid JSON at line 2, column 27 (number "
                     "overflow parsing '1e999')"),
            std::string::npos)
      << msg;
}

TEST(SpecConvert, GoodSpecGivesTheDocumentedJob) {
  const engine::Job job = ToEngineJob(ParseSpecJson(R"({
      "input": {"layout": "latlong", "face_size": 64, "rotation_deg": 90, "sanitize": "strict"},
      "irradiance": {"size": 16, "profile": "reference"},
      "sh": {"order": 4},
      "specular": {"lobe": "ggx", "size": 128, "levels": [{"roughness": 0.0},
                   {"roughness": 0.25, "size": 64}, {"roughness": 1.0}]},
      "pixel": "half"})"));
  EXPECT_EQ(job.input.layout, engine::Layout::kLatLong);
  EXPECT_EQ(job.input.face_size, 64);
  EXPECT_EQ(job.input.rotation_deg, 90);
  EXPECT_EQ(job.input.sanitize, engine::SanitizePolicy::kStrict);
  ASSERT_TRUE(job.irradiance);
  EXPECT_EQ(job.irradiance->size, 16);
  EXPECT_EQ(job.irradiance->profile, engine::Profile::kReference);
  ASSERT_TRUE(job.sh);
  EXPECT_EQ(job.sh->order, 4);
  ASSERT_TRUE(job.specular);
  EXPECT_EQ(job.specular->lobe, engine::Lobe::kGgx);
  EXPECT_EQ(job.specular->size, 128);
  ASSERT_EQ(job.specular->levels.size(), 3u);
  EXPECT_EQ(job.specular->levels[1].roughness, 0.25);
  EXPECT_EQ(job.specular->levels[1].size, 64);
  EXPECT_EQ(job.pixel, engine::PixelType::kHalf);
  // Absent sections ask for nothing; absent scalars take the documented defaults.
  const engine::Job sh_only = ToEngineJob(ParseSpecJson(R"({"sh": {}})"));
  EXPECT_FALSE(sh_only.irradiance);
  EXPECT_FALSE(sh_only.specular);
  EXPECT_EQ(sh_only.sh->order, engine::kDefaultShOrder);
  EXPECT_EQ(sh_only.input.layout, engine::Layout::kAuto);
  EXPECT_EQ(sh_only.input.sanitize, engine::SanitizePolicy::kClamp);
  EXPECT_EQ(sh_only.input.max_value, engine::kDefaultMaxValue);
  EXPECT_EQ(sh_only.pixel, engine::PixelType::kFloat);
  const engine::Job irr = ToEngineJob(ParseSpecJson(R"({"irradiance": {}})"));
  EXPECT_EQ(irr.irradiance->size, engine::kDefaultIrradianceSize);
}

// Resolve: alpha = roughness^2 (CONVENTIONS), roughness 0 is the mirror level, Blinn levels
// record their shininess, and a level's kind must match the lobe.
TEST(SpecConvert, ResolveTurnsLevelsIntoKernels) {
  engine::Job job = ToEngineJob(ParseSpecJson(
      R"({"specular": {"lobe": "ggx", "levels": [{"roughness": 0.0}, {"roughness": 0.5}]}})"));
  engine::Resolve(job, 64);
  EXPECT_EQ(job.specular->levels[0].kernel.type, engine::LevelKernel::Type::kMirror);
  EXPECT_EQ(job.specular->levels[0].size, 64);
  EXPECT_EQ(job.specular->levels[1].kernel.type, engine::LevelKernel::Type::kGgx);
  EXPECT_EQ(job.specular->levels[1].kernel.alpha, 0.25);
  engine::Job blinn = ToEngineJob(
      ParseSpecJson(R"({"specular": {"lobe": "blinn", "levels": [{"shininess": 32}]}})"));
  engine::Resolve(blinn, 64);
  EXPECT_EQ(blinn.specular->levels[0].kernel.type, engine::LevelKernel::Type::kPhong);
  EXPECT_EQ(blinn.specular->levels[0].kernel.shininess, 32.0);
  EXPECT_EQ(blinn.specular->levels[0].kernel.exponent, engine::BlinnToPhongExponent(32.0));
}

}  // namespace
}  // namespace probebake::service
