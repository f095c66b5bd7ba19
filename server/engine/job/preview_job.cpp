#include "engine/job/preview_job.h"

#include "engine/base/errors.h"
#include "engine/base/exact_number.h"

namespace probebake::engine {

namespace {
std::string List(const std::vector<double>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + ExactNumber(v[i]);
  return s;
}
void Fail(const std::string& field, const std::string& what) {
  throw EngineError(ErrorCode::kInvalidSpec, "preview." + field + ": " + what);
}
// "preview.<field>: <v> is outside <range>" unless lo < v <= hi (lo <= v with `lo_closed`), the
// wording of every range error of the spec (service/spec_checks.h).
void CheckIn(const std::string& field, double v, double lo, double hi, bool lo_closed,
             const char* range) {
  if (!((lo_closed ? v >= lo : v > lo) && v <= hi))
    Fail(field, ExactNumber(v) + " is outside " + range);
}
void CheckEach(const std::string& field, const std::vector<double>& values, double lo, double hi,
               bool lo_closed, const char* range) {
  for (std::size_t i = 0; i < values.size(); ++i)
    CheckIn(field + "[" + std::to_string(i) + "]", values[i], lo, hi, lo_closed, range);
}
}  // namespace

void ValidatePreview(const PreviewJob& p) {
  if (p.roughness.empty()) Fail("roughness", "needs at least one value");
  CheckEach("roughness", p.roughness, 0.0, 1.0, false, "(0, 1]");
  if (p.metalness.empty()) Fail("metalness", "needs at least one value");
  CheckEach("metalness", p.metalness, 0.0, 1.0, true, "[0, 1]");
  CheckEach("base_color", {p.base_color[0], p.base_color[1], p.base_color[2]}, 0.0, 1.0, true,
            "[0, 1]");
  // The columns: roughness, or the phong / blinn list when one is given (an empty one takes its
  // columns from the bake's levels, checked when they are known: RenderPreview).
  const std::vector<double>& columns = !p.exponent.empty()    ? p.exponent
                                       : !p.shininess.empty() ? p.shininess
                                                              : p.roughness;
  const char* column_field = !p.exponent.empty()    ? "exponent"
                             : !p.shininess.empty() ? "shininess"
                                                    : "roughness";
  if (!p.ao.empty() && p.ao.size() != columns.size())
    Fail("ao", std::string("needs one value per ") + column_field + " column (" +
                   std::to_string(columns.size()) + "), got " + std::to_string(p.ao.size()));
  CheckEach("ao", p.ao, 0.0, 1.0, false, "(0, 1]");
  CheckIn("ao_roughness", p.ao_roughness, 0.0, 1.0, false, "(0, 1]");
  if (p.sphere_size < 4 || p.sphere_size > kMaxPreviewSphereSize)
    Fail("sphere_size", std::to_string(p.sphere_size) + " is outside [4, " +
                            std::to_string(kMaxPreviewSphereSize) + "]");
  const std::size_t spheres = columns.size() * (p.metalness.size() + (p.ao_row ? 1 : 0));
  if (spheres > kMaxPreviewSpheres)
    Fail(column_field, "the grid has " + std::to_string(spheres) + " spheres, at most " +
                          std::to_string(kMaxPreviewSpheres));
  if (p.correction != "none" && p.correction != "frostbite" && p.correction != "fitted")
    Fail("correction", "must be \"none\", \"frostbite\" or \"fitted\", got \"" +
                           p.correction.substr(0, 40) + "\"");
  for (const auto& [field, list] : {std::pair{"exponent", &p.exponent}, {"shininess", &p.shininess}}) {
    CheckEach(field, *list, 0.0, 1e7, false, "(0, 1e7]");
    if (list->size() > static_cast<std::size_t>(kMaxPreviewSpheres))
      Fail(field, "at most " + std::to_string(kMaxPreviewSpheres) + " columns");
  }
  if (!p.exponent.empty() && !p.shininess.empty())
    Fail("exponent", "give preview.exponent (phong) or preview.shininess (blinn), not both");
  if (p.truth_face_size < 16 || p.truth_face_size > 512)
    Fail("truth_face_size", std::to_string(p.truth_face_size) + " is outside [16, 512]");
  if ((p.truth_face_size & (p.truth_face_size - 1)) != 0)
    Fail("truth_face_size",
         std::to_string(p.truth_face_size) + " is not a power of two (16, 32, ..., 512)");
}

std::string PreviewKeyText(const PreviewJob& p) {
  std::string t;
  const auto line = [&t](const char* k, const std::string& v) {
    t += std::string("preview.") + k + "=" + v + "\n";
  };
  line("roughness", List(p.roughness));
  // Only when given, so the key of a GGX preview is what it was before these fields existed.
  if (!p.exponent.empty()) line("exponent", List(p.exponent));
  if (!p.shininess.empty()) line("shininess", List(p.shininess));
  line("metalness", List(p.metalness));
  line("base_color", List({p.base_color[0], p.base_color[1], p.base_color[2]}));
  line("ao_row", p.ao_row ? "true" : "false");
  if (p.ao_row) {
    line("ao", p.ao.empty() ? "auto" : List(p.ao));
    line("ao_roughness", ExactNumber(p.ao_roughness));
  }
  line("sphere_size", std::to_string(p.sphere_size));
  line("truth_face_size", std::to_string(p.truth_face_size));
  line("correction", p.correction);
  return t;
}

}  // namespace probebake::engine
