#include "contract/spec_json.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <vector>

namespace probebake::contract {

namespace {

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;

// One pass of nlohmann's strict parser (RFC 8259: no trailing commas, no comments) that also
// tracks where it is, for the first key given twice and for where an error is. No spec or batch
// field is nested deeper than 5 levels; deeper text is refused at kMaxJsonDepth (README, "The job
// spec"), which also bounds the parse's stack.
struct PathParse {
  nlohmann::json value;
  std::optional<std::string> duplicate;
  std::optional<std::string> syntax_error;  // "<path>: <what>" or "<what>"
};

class PathSax final : public nlohmann::json_sax<nlohmann::json> {
 public:
  PathSax(const std::string& json, PathParse& out)
      : json_(json), out_(out), dom_(out.value, false) {}

  bool null() override { return dom_.null(); }
  bool boolean(bool v) override { return dom_.boolean(v); }
  bool number_integer(number_integer_t v) override { return dom_.number_integer(v); }
  bool number_unsigned(number_unsigned_t v) override { return dom_.number_unsigned(v); }
  bool number_float(number_float_t v, const string_t& s) override {
    return dom_.number_float(v, s);
  }
  bool string(string_t& v) override { return dom_.string(v); }
  bool binary(binary_t& v) override { return dom_.binary(v); }
  bool start_object(std::size_t n) override { return Open(true) && dom_.start_object(n); }
  bool start_array(std::size_t n) override { return Open(false) && dom_.start_array(n); }
  bool end_object() override {
    frames_.pop_back();
    return dom_.end_object();
  }
  bool end_array() override {
    frames_.pop_back();
    return dom_.end_array();
  }
  bool key(string_t& k) override {
    Frame& frame = frames_.back();
    frame.last_key = k;
    if (!frame.keys.insert(k).second && !out_.duplicate) out_.duplicate = Join(Path(), k);
    return dom_.key(k);
  }
  bool parse_error(std::size_t position, const std::string&,
                   const nlohmann::detail::exception& e) override {
    // Line and column of the byte nlohmann stopped at (1-based).
    const std::size_t at = std::min<std::size_t>(position > 0 ? position - 1 : 0, json_.size());
    const std::size_t line = 1 + std::count(json_.begin(), json_.begin() + at, '\n');
    const std::size_t line_start = json_.rfind('\n', at == 0 ? 0 : at - 1);
    const std::size_t column = at - (line_start == std::string::npos ? 0 : line_start + 1) + 1;
    // nlohmann's text after its "[json.exception.parse_error.101] parse error at ...: " (or its
    // "[json.exception.out_of_range.406] " before a number too large for a double).
    std::string what = e.what();
    const auto syntax = what.find("syntax error");
    if (syntax != std::string::npos) {
      what = what.substr(syntax) + "; trailing commas and comments are not JSON";
    } else if (const auto p = what.find("] "); p != std::string::npos) {
      what = what.substr(p + 2);
    }
    Fail("not valid JSON at line " + std::to_string(line) + ", column " + std::to_string(column) +
         " (" + what + ")");
    return false;
  }

 private:
  struct Frame {
    std::string segment;  // the key this value is under in its parent object, or "[]"
    bool object = false;
    std::set<std::string> keys;
    std::string last_key;
  };

  static std::string Join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

  // The path of the innermost open value ("a.b[].c"), built only for a message.
  std::string Path() const {
    std::string path;
    for (std::size_t i = 1; i < frames_.size(); ++i) {
      path = frames_[i].segment == "[]" ? path + "[]" : Join(path, frames_[i].segment);
    }
    return path;
  }

  bool Open(bool object) {
    if (frames_.size() == kMaxJsonDepth) {
      Fail("nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
      return false;
    }
    std::string segment;
    if (!frames_.empty()) segment = frames_.back().object ? frames_.back().last_key : "[]";
    frames_.push_back({std::move(segment), object, {}, {}});
    return true;
  }

  void Fail(const std::string& what) {
    const std::string where = Path();
    out_.syntax_error = (where.empty() ? "" : where + ": ") + what;
  }

  const std::string& json_;
  PathParse& out_;
  nlohmann::detail::json_sax_dom_parser<nlohmann::json> dom_;
  std::vector<Frame> frames_;
};

PathParse ParseWithPaths(const std::string& json) {
  PathParse out;
  PathSax sax(json, out);
  nlohmann::json::sax_parse(json, &sax);
  return out;
}

// Edit distance with adjacent transpositions (optimal string alignment; docs/CONVENTIONS.md, "The
// job spec"): "szie" -> "size" is 1.
std::size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    }
  }
  return d[a.size()][b.size()];
}

std::string UnknownFieldMessage(const std::string& path, const std::string& key,
                                const Descriptor& message) {
  std::vector<std::string> names;
  std::string list;
  for (int i = 0; i < message.field_count(); ++i) {
    names.push_back(message.field(i)->name());
    list += (list.empty() ? "" : ", ") + names.back();
  }
  if (const auto closest = ClosestName(key, names)) {
    return path + ": unknown field; did you mean \"" + *closest + "\"?";
  }
  return path + ": unknown field (the fields here: " + list + ")";
}

// The field of `message` that protobuf's JSON parser reads `key` into: its proto name
// ("face_size") or its JSON name ("faceSize").
const FieldDescriptor* FieldNamed(const Descriptor& message, const std::string& key) {
  if (const FieldDescriptor* f = message.FindFieldByName(key)) return f;
  for (int i = 0; i < message.field_count(); ++i) {
    if (message.field(i)->json_name() == key) return message.field(i);
  }
  return nullptr;
}

std::string KindOf(const nlohmann::json& v) {
  if (v.is_string()) return "a string (" + v.dump() + ")";
  if (v.is_number()) return "a number (" + v.dump() + ")";
  if (v.is_boolean()) return std::string("a boolean (") + (v.get<bool>() ? "true" : "false") + ")";
  if (v.is_array()) return "a list";
  if (v.is_null()) return "null";
  return "an object";
}

void CheckMessage(const nlohmann::json& value, const Descriptor& message, const std::string& path,
                  const std::string& what);

// One value of `field` (an element, for a repeated field) at `path`.
void CheckValue(const nlohmann::json& v, const FieldDescriptor& field, const std::string& path,
                const std::string& what) {
  const auto fail = [&](const char* expected) {
    throw BadInputError(what + ": " + path + ": " + expected + " is expected, not " + KindOf(v));
  };
  switch (field.cpp_type()) {
    case FieldDescriptor::CPPTYPE_MESSAGE:
      if (!v.is_object()) fail("an object");
      CheckMessage(v, *field.message_type(), path, what);
      break;
    case FieldDescriptor::CPPTYPE_STRING:
      if (!v.is_string()) fail("a string");
      break;
    case FieldDescriptor::CPPTYPE_BOOL:
      if (!v.is_boolean()) fail("true or false");
      break;
    case FieldDescriptor::CPPTYPE_INT64:
    case FieldDescriptor::CPPTYPE_UINT64:
      // proto3's JSON mapping writes 64-bit integers as decimal strings (JavaScript numbers
      // hold 53 bits), so both forms are read.
      if (!v.is_number() && !v.is_string()) fail("an integer (a number or a decimal string)");
      break;
    case FieldDescriptor::CPPTYPE_ENUM:
      if (!v.is_string() && !v.is_number()) fail("a name");
      break;
    default:  // 32-bit integers, float, double
      if (!v.is_number()) fail("a number");
      break;
  }
}

// protobuf's JSON parser is lenient where a spec must not be: it reads "32" as the number 32.
// This walk refuses every value whose JSON type is not the field's, and names unknown fields
// with the closest known one. What it lets through, protobuf's parser then reads.
void CheckMessage(const nlohmann::json& value, const Descriptor& message, const std::string& path,
                  const std::string& what) {
  // protobuf's parser keeps the last of "lod_mapping" and "lodMapping" silently.
  std::map<const FieldDescriptor*, std::string> seen;  // field -> the key it was given under
  for (const auto& [key, v] : value.items()) {
    const std::string here = path.empty() ? key : path + "." + key;
    const FieldDescriptor* field = FieldNamed(message, key);
    if (!field) throw BadInputError(what + ": " + UnknownFieldMessage(here, key, message));
    if (const auto [it, first] = seen.emplace(field, key); !first) {
      throw BadInputError(what + ": " + here + ": the field is given twice (" + it->second +
                          " and " + key + ")");
    }
    if (v.is_null()) continue;  // proto3 JSON: null is the field's default
    if (field->is_map()) continue;
    if (!field->is_repeated()) {
      CheckValue(v, *field, here, what);
      continue;
    }
    if (!v.is_array()) {
      throw BadInputError(what + ": " + here + ": a list is expected, not " + KindOf(v));
    }
    for (std::size_t i = 0; i < v.size(); ++i) {
      CheckValue(v[i], *field, here + "[" + std::to_string(i) + "]", what);
    }
  }
}

}  // namespace

std::optional<std::string> ClosestName(const std::string& name,
                                       const std::vector<std::string>& known) {
  // Names are short; a long one is no misspelling (and that bounds the cost of the distance).
  if (name.size() > 64) return std::nullopt;
  std::optional<std::string> closest;
  std::size_t best = std::string::npos;
  for (const std::string& k : known) {
    const std::size_t d = EditDistance(name, k);
    if (d < best) {
      best = d;
      closest = k;
    }
  }
  // Close: at most two edits, and at most a third of the longer name's letters.
  if (!closest || best > 2 || 3 * best > std::max(name.size(), closest->size()))
    return std::nullopt;
  return closest;
}

std::optional<std::string> FirstDuplicateKey(const std::string& json) {
  return ParseWithPaths(json).duplicate;
}

void ParseJsonStrictly(const std::string& json, google::protobuf::Message& message,
                       const std::string& what) {
  const PathParse parsed = ParseWithPaths(json);
  // protobuf's JSON parser keeps the last of repeated keys silently, so a reviewer reading the
  // first would see another spec than the one baked.
  if (parsed.duplicate)
    throw BadInputError(what + ": " + *parsed.duplicate + ": the key is given twice");
  if (parsed.syntax_error) throw BadInputError(what + ": " + *parsed.syntax_error);
  if (!parsed.value.is_object()) {
    throw BadInputError(what + ": a JSON object is expected, not " + KindOf(parsed.value));
  }
  CheckMessage(parsed.value, *message.GetDescriptor(), "", what);
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto status = google::protobuf::util::JsonStringToMessage(json, &message, options);
  if (!status.ok()) {
    throw BadInputError(what + ": " +
                        std::string(status.message().data(), status.message().size()));
  }
}

v1::BakeSpec ParseSpecJson(const std::string& json) {
  v1::BakeSpec spec;
  ParseJsonStrictly(json, spec, "spec");
  return spec;
}

std::string SpecToJson(const v1::BakeSpec& spec) {
  std::string out;
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  (void)google::protobuf::util::MessageToJsonString(spec, &out, options);
  return out;
}

}  // namespace probebake::contract
