// The spec reference (README.md, "The job spec" and "The scene": every table whose header is
// `| field | values | default |`) against the proto and the validator, so the table cannot drift:
//   - every leaf field of probebake.v1.BakeSpec has a row, and every field a row names is a leaf
//     field of the proto (paths as the README writes them: `specular.levels[].size`, a repeated
//     field ends in `[]`);
//   - for a string field the validator reads as a choice, the values in backticks in the row's
//     values column are exactly the names the validator accepts. The accepted names come from the
//     validator itself: a spec with an unknown name goes through the real parser
//     (service::ParseSpecJson, ToEngineJob) and its error lists them ("... is not one of "a",
//     "b""); a string field that is not a choice must accept any name;
//   - for a number field whose validator reports its range ("... is outside [lo, hi]"), the first
//     range in the row's values column (`lo..hi` for a closed range, or `[lo, hi]`, `(lo, hi]`) is
//     that range.
#include <google/protobuf/descriptor.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "engine/base/errors.h"
#include "probebake/v1/spec.pb.h"
#include "service/spec_convert.h"

namespace probebake {
namespace {

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;

struct Row {
  std::vector<std::string> fields;  // backticked names of the field column
  std::string values;               // the values column as written
  int line = 0;
};

std::vector<std::string> Backticked(const std::string& text) {
  std::vector<std::string> out;
  for (std::size_t p = text.find('`'); p != std::string::npos; p = text.find('`', p)) {
    const std::size_t q = text.find('`', p + 1);
    if (q == std::string::npos) break;
    out.push_back(text.substr(p + 1, q - p - 1));
    p = q + 1;
  }
  return out;
}

std::string Trim(const std::string& s) {
  const std::size_t a = s.find_first_not_of(" \t");
  const std::size_t b = s.find_last_not_of(" \t");
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

// The rows of every `| field | values | default |` table of the README.
std::vector<Row> ReadSpecRows() {
  std::ifstream in(PROBEBAKE_SOURCE_DIR "/README.md");
  EXPECT_TRUE(in) << "cannot read " PROBEBAKE_SOURCE_DIR "/README.md";
  std::vector<Row> rows;
  std::string line;
  int number = 0;
  bool in_table = false;
  while (std::getline(in, line)) {
    ++number;
    const std::string t = Trim(line);
    if (t == "| field | values | default |") {
      in_table = true;
      continue;
    }
    if (!in_table) continue;
    if (t.empty() || t[0] != '|') {
      in_table = false;
      continue;
    }
    if (t.rfind("|---", 0) == 0) continue;
    // | field | values | default |: the first two cells.
    const std::size_t a = t.find('|', 1);
    const std::size_t b = a == std::string::npos ? a : t.find('|', a + 1);
    EXPECT_NE(b, std::string::npos) << "README.md:" << number << ": a row needs three cells";
    if (b == std::string::npos) continue;
    Row r;
    r.fields = Backticked(t.substr(1, a - 1));
    r.values = t.substr(a + 1, b - a - 1);
    r.line = number;
    EXPECT_FALSE(r.fields.empty()) << "README.md:" << number << ": no field in backticks";
    rows.push_back(std::move(r));
  }
  return rows;
}

// Every leaf field of `message` under `prefix`, with its descriptor.
void Leaves(const Descriptor& message, const std::string& prefix,
            std::map<std::string, const FieldDescriptor*>& out) {
  for (int i = 0; i < message.field_count(); ++i) {
    const FieldDescriptor& f = *message.field(i);
    const std::string path = prefix + f.name() + (f.is_repeated() ? "[]" : "");
    if (f.cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
      Leaves(*f.message_type(), path + ".", out);
    } else {
      out[path] = &f;
    }
  }
}

// A valid spec holding the section of `path` with what that section needs; the lobe of its
// specular section or material is the one whose parameter `path` names.
nlohmann::json BaseSpec(const std::string& path) {
  const std::string lobe = path.find("exponent") != std::string::npos    ? "phong"
                           : path.find("shininess") != std::string::npos ? "blinn"
                                                                         : "ggx";
  const std::string param = lobe == "ggx"     ? "roughness"
                            : lobe == "phong" ? "exponent"
                                              : "shininess";
  const nlohmann::json specular = {{"lobe", lobe}, {"levels", {{{param, 0.5}}}}};
  const std::string section = path.substr(0, path.find_first_of(".["));
  if (section == "scene") {
    return {{"scene", {{"materials", {{{"name", "m"}, {"lobe", lobe}, {param, {0.5}}}}}}}};
  }
  if (section == "specular" || section == "preview") {
    nlohmann::json spec = {{"specular", specular}};
    if (section == "preview") spec["preview"] = nlohmann::json::object();
    return spec;
  }
  if (section == "outputs") return {{"sh", nlohmann::json::object()}, {"specular", specular}};
  if (section == "irradiance") return {{"irradiance", nlohmann::json::object()}};
  return {{"sh", nlohmann::json::object()}};  // input.*, sh.*, pixel
}

// Sets the field at `path` (a `[]` segment: its first element) to `value`.
void SetAt(nlohmann::json& spec, const std::string& path, const nlohmann::json& value) {
  nlohmann::json* at = &spec;
  std::stringstream segments(path);
  std::string seg;
  std::vector<std::string> parts;
  while (std::getline(segments, seg, '.')) parts.push_back(seg);
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const bool repeated = parts[i].size() > 2 && parts[i].ends_with("[]");
    const std::string name = repeated ? parts[i].substr(0, parts[i].size() - 2) : parts[i];
    const bool last = i + 1 == parts.size();
    if (last) {
      (*at)[name] = repeated ? nlohmann::json::array({value}) : value;
    } else if (repeated) {
      if (!at->contains(name) || (*at)[name].empty()) (*at)[name] = {nlohmann::json::object()};
      at = &(*at)[name][0];
    } else {
      if (!at->contains(name)) (*at)[name] = nlohmann::json::object();
      at = &(*at)[name];
    }
  }
}

// The validator's error for `spec`, or "" when it converts.
std::string ValidatorError(const nlohmann::json& spec) {
  try {
    (void)service::ToEngineJob(service::ParseSpecJson(spec.dump()));
  } catch (const engine::EngineError& e) {
    return e.what();
  }
  return {};
}

// The path as the validator's messages write it: the first element of every list.
std::string IndexedPath(std::string path) {
  for (std::size_t p = path.find("[]"); p != std::string::npos; p = path.find("[]", p))
    path.replace(p, 2, "[0]");
  return path;
}

constexpr const char* kUnknownName = "no-such-name";

// The quoted names after `"<kUnknownName>" is not one of ` in `error`, or nullopt.
std::optional<std::set<std::string>> AcceptedNames(const std::string& error) {
  const std::string lead = std::string("\"") + kUnknownName + "\" is not one of ";
  const std::size_t p = error.find(lead);
  if (p == std::string::npos) return std::nullopt;
  std::set<std::string> names;
  static const std::regex name_re(R"(^(, )?"([^"]*)\")");
  std::string rest = error.substr(p + lead.size());
  std::smatch m;
  while (std::regex_search(rest, m, name_re)) {
    names.insert(m[2]);
    rest = m.suffix();
  }
  return names;
}

// A number as the README and the validator write it: 1e-4, 3.4e+38, 2^50.
double ParseNumber(const std::string& s) {
  if (const std::size_t caret = s.find('^'); caret != std::string::npos) {
    return std::pow(std::stod(s.substr(0, caret)), std::stod(s.substr(caret + 1)));
  }
  return std::stod(s);
}

struct Range {
  bool lo_open = false, hi_open = false;
  double lo = 0, hi = 0;
  std::string text;
};

// The first range in `text`: `lo..hi`, `[lo, hi]`, `(lo, hi]`, `[lo, hi)`, `(lo, hi)`.
std::optional<Range> FirstRange(std::string text) {
  for (std::size_t p = text.find("\u2212"); p != std::string::npos; p = text.find("\u2212"))
    text.replace(p, 3, "-");
  static const std::string num = R"((-?[0-9][0-9.]*(?:e[-+]?[0-9]+)?(?:\^[0-9]+)?))";
  static const std::regex interval(R"(([\[(])\s*)" + num + R"(\s*,\s*)" + num + R"(\s*([\])]))");
  static const std::regex dots(num + R"(\.\.)" + num);
  std::smatch a, b;
  const bool has_a = std::regex_search(text, a, interval);
  const bool has_b = std::regex_search(text, b, dots);
  if (!has_a && !has_b) return std::nullopt;
  Range r;
  if (has_a && (!has_b || a.position(0) < b.position(0))) {
    r = {a[1] == "(", a[4] == ")", ParseNumber(a[2]), ParseNumber(a[3]), a[0]};
  } else {
    r = {false, false, ParseNumber(b[1]), ParseNumber(b[2]), b[0]};
  }
  return r;
}

bool SameNumber(double a, double b) {
  return std::abs(a - b) <= 1e-12 * std::max(1.0, std::abs(b));
}

TEST(SpecReference, EveryProtoFieldHasARowAndEveryRowAField) {
  std::map<std::string, const FieldDescriptor*> leaves;
  Leaves(*v1::BakeSpec::descriptor(), "", leaves);
  ASSERT_GT(leaves.size(), 40u);  // the walk found the proto's fields
  std::map<std::string, int> row_of;
  for (const Row& r : ReadSpecRows()) {
    for (const std::string& f : r.fields) {
      EXPECT_TRUE(leaves.contains(f))
          << "README.md:" << r.line << ": `" << f << "` is not a leaf field of BakeSpec";
      EXPECT_FALSE(row_of.contains(f)) << "README.md:" << r.line << ": `" << f
                                       << "` has a row already (line " << row_of[f] << ")";
      row_of[f] = r.line;
    }
  }
  for (const auto& [path, field] : leaves) {
    EXPECT_TRUE(row_of.contains(path))
        << "README.md: no row for `" << path << "` (" << field->full_name() << ")";
  }
}

TEST(SpecReference, ChoicesAndRangesAreTheValidators) {
  std::map<std::string, const FieldDescriptor*> leaves;
  Leaves(*v1::BakeSpec::descriptor(), "", leaves);
  int choices = 0, ranges = 0;
  for (const Row& r : ReadSpecRows()) {
    for (const std::string& path : r.fields) {
      if (!leaves.contains(path)) continue;  // reported by the test above
      const FieldDescriptor& field = *leaves[path];
      nlohmann::json spec = BaseSpec(path);
      ASSERT_EQ(ValidatorError(spec), "") << "the base spec of " << path << ": " << spec.dump();
      const std::string where = "README.md:" + std::to_string(r.line) + ": `" + path + "`: ";
      switch (field.cpp_type()) {
        case FieldDescriptor::CPPTYPE_STRING: {
          SetAt(spec, path, kUnknownName);
          const std::string error = ValidatorError(spec);
          if (error.empty()) continue;  // a free-form string (a name)
          const auto accepted = AcceptedNames(error);
          if (!accepted) {
            ADD_FAILURE() << where
                          << "an unknown name gives an error that lists no names: " << error;
            continue;
          }
          EXPECT_EQ(error.rfind(IndexedPath(path) + ": ", 0), 0u) << where << error;
          const std::vector<std::string> listed = Backticked(r.values);
          EXPECT_EQ(std::set<std::string>(listed.begin(), listed.end()), *accepted)
              << where << "the values column lists other names than the validator accepts ("
              << error << ")";
          ++choices;
          break;
        }
        case FieldDescriptor::CPPTYPE_DOUBLE:
        case FieldDescriptor::CPPTYPE_FLOAT:
        case FieldDescriptor::CPPTYPE_UINT32:
        case FieldDescriptor::CPPTYPE_UINT64:
        case FieldDescriptor::CPPTYPE_INT32:
        case FieldDescriptor::CPPTYPE_INT64: {
          const bool real = field.cpp_type() == FieldDescriptor::CPPTYPE_DOUBLE ||
                            field.cpp_type() == FieldDescriptor::CPPTYPE_FLOAT;
          const bool wide = field.cpp_type() == FieldDescriptor::CPPTYPE_UINT64;
          SetAt(spec, path,
                real   ? nlohmann::json(1e300)
                : wide ? nlohmann::json(std::uint64_t{1} << 62)
                       : nlohmann::json(2147483647));
          const std::string error = ValidatorError(spec);
          const auto outside = error.find(" is outside ");
          if (outside == std::string::npos) continue;  // a range the validator words otherwise
          EXPECT_EQ(error.rfind(IndexedPath(path) + ": ", 0), 0u) << where << error;
          const auto said = FirstRange(error.substr(outside));
          ASSERT_TRUE(said) << error;
          const auto written = FirstRange(r.values);
          if (!written) {
            ADD_FAILURE() << where << "no range in the values column; the validator's is "
                          << said->text;
            continue;
          }
          EXPECT_TRUE(written->lo_open == said->lo_open && written->hi_open == said->hi_open &&
                      SameNumber(written->lo, said->lo) && SameNumber(written->hi, said->hi))
              << where << "the row says " << written->text << ", the validator " << said->text;
          ++ranges;
          break;
        }
        default:
          break;
      }
    }
  }
  // The checks ran: the spec has more than ten choices and ten checked ranges.
  EXPECT_GT(choices, 10);
  EXPECT_GT(ranges, 10);
}

// The probe of the test itself: a choice list is read from the validator's own wording.
TEST(SpecReference, ReadsTheValidatorsWording) {
  const auto names = AcceptedNames(std::string("sh.window: \"") + kUnknownName +
                                   "\" is not one of \"none\", \"hanning\"");
  ASSERT_TRUE(names);
  EXPECT_EQ(*names, (std::set<std::string>{"none", "hanning"}));
  const auto r = FirstRange("[1e-4, 0.1]: the error budget; 1..8");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->lo, 1e-4);
  EXPECT_EQ(r->hi, 0.1);
  const auto d = FirstRange("\u2212360..360, about +Y");
  ASSERT_TRUE(d);
  EXPECT_EQ(d->lo, -360);
  EXPECT_FALSE(d->lo_open);
  EXPECT_EQ(FirstRange("1..2^50")->hi, std::pow(2.0, 50));
}

}  // namespace
}  // namespace probebake
