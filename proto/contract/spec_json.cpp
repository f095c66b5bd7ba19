#include "contract/spec_json.h"

#include <google/protobuf/util/json_util.h>

namespace probebake::contract {

v1::BakeSpec ParseSpecJson(const std::string& json) {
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
