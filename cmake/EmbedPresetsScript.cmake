# Called at build time by proto/contract/CMakeLists.txt: OUT=<cpp>, SOURCES=<list of .json files>.
# Writes every spec preset's name (the file name without .json) and text into one C++ table.
set(entries "")
foreach(src ${SOURCES})
  get_filename_component(name ${src} NAME_WE)
  file(READ ${src} text)
  string(FIND "${text}" ")pbjson\"" bad)
  if(NOT bad EQUAL -1)
    message(FATAL_ERROR "${src} contains the raw-string delimiter")
  endif()
  string(APPEND entries "    {\"${name}\", R\"pbjson(${text})pbjson\"},\n")
endforeach()
file(WRITE ${OUT}.tmp
"// Generated from examples/presets/*.json at build time. Do not edit.\n#include \"contract/presets.h\"\n\n#include <iterator>\n\nnamespace probebake::contract {\nnamespace {\nconst PresetText kPresets[] = {\n${entries}};\n}  // namespace\n\nstd::span<const PresetText> EmbeddedPresetTexts() { return kPresets; }\n\n}  // namespace probebake::contract\n")
file(COPY_FILE ${OUT}.tmp ${OUT} ONLY_IF_DIFFERENT)
file(REMOVE ${OUT}.tmp)
