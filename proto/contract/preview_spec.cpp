#include "contract/preview_spec.h"

#include <fstream>
#include <sstream>

#include "contract/spec_json.h"

namespace probebake::contract {

v1::BakeSpec PreviewSpec(const std::string& spec_path) {
  std::string text = kDefaultPreviewSpec;
  if (!spec_path.empty()) {
    std::ifstream in(spec_path, std::ios::binary);
    if (!in) throw BadInputError(spec_path + ": cannot open the spec");
    std::ostringstream s;
    s << in.rdbuf();
    text = s.str();
  }
  v1::BakeSpec spec;
  try {
    spec = ParseSpecJson(text);
  } catch (const BadInputError& e) {
    throw BadInputError((spec_path.empty() ? "default preview spec" : spec_path) + ": " + e.what());
  }
  if (!spec.has_preview()) spec.mutable_preview();
  return spec;
}

}  // namespace probebake::contract
