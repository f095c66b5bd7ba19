#include "contract/spec_json.h"

#include <google/protobuf/util/json_util.h>

#include <nlohmann/json.hpp>
#include <set>
#include <vector>

namespace probebake::contract {

std::optional<std::string> FirstDuplicateKey(const std::string& json) {
  struct Frame {
    bool object = false;
    std::string path;
    std::set<std::string> keys;
  };
  std::vector<Frame> stack;
  std::string last_key;
  std::optional<std::string> duplicate;
  const auto child_path = [&]() -> std::string {
    if (stack.empty()) return "";
    const Frame& parent = stack.back();
    if (!parent.object) return parent.path + "[]";
    return parent.path.empty() ? last_key : parent.path + "." + last_key;
  };
  nlohmann::json::parser_callback_t callback = [&](int, nlohmann::json::parse_event_t event,
                                                   nlohmann::json& parsed) {
    using E = nlohmann::json::parse_event_t;
    switch (event) {
      case E::object_start:
      case E::array_start:
        stack.push_back({event == E::object_start, child_path(), {}});
        break;
      case E::object_end:
      case E::array_end:
        if (!stack.empty()) stack.pop_back();
        break;
      case E::key:
        last_key = parsed.get<std::string>();
        if (!stack.empty() && !stack.back().keys.insert(last_key).second && !duplicate) {
          duplicate = stack.back().path.empty() ? last_key : stack.back().path + "." + last_key;
        }
        break;
      case E::value:
        break;
    }
    return true;
  };
  const nlohmann::json parsed = nlohmann::json::parse(json, callback, /*allow_exceptions=*/false);
  (void)parsed;
  return duplicate;
}

v1::BakeSpec ParseSpecJson(const std::string& json) {
  // protobuf's JSON parser keeps the last of repeated keys silently, so a reviewer reading the
  // first would see another spec than the one baked.
  if (const auto key = FirstDuplicateKey(json)) {
    throw BadInputError("spec: " + *key + ": the key is given twice");
  }
  v1::BakeSpec spec;
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto status = google::protobuf::util::JsonStringToMessage(json, &spec, options);
  if (!status.ok()) {
    throw BadInputError("spec: " + std::string(status.message().data(), status.message().size()));
  }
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
