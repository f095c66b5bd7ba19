# The engine: one static library per layer, each a folder of server/engine/, linked in the order
# below so the layers form an acyclic graph (README, "Layout"). A layer's sources may include the
# headers of its own folder and of the layers it names in DEPS (and theirs, transitively); the
# `layering` test (tests/layering/check_layers.py) reads this table from the build tree and fails
# on any other include, on a cycle between files, on OpenCL API calls outside opencl/, and on
# network headers anywhere in the engine. No layer links gRPC or protobuf.
set_property(GLOBAL PROPERTY PROBEBAKE_ENGINE_LAYERS "")
function(probebake_engine_layer name)
  cmake_parse_arguments(L "" "" "DEPS;PUBLIC_LIBS;PRIVATE_LIBS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  set(target probebake_engine_${name})
  if(sources)
    add_library(${target} STATIC ${sources})
    target_compile_options(${target} PRIVATE ${PROBEBAKE_WARNINGS})
    set(scope PUBLIC)
  else()
    add_library(${target} INTERFACE)
    set(scope INTERFACE)
  endif()
  target_include_directories(${target} ${scope} ${PROJECT_SOURCE_DIR}/server)
  foreach(dep ${L_DEPS})
    target_link_libraries(${target} ${scope} probebake_engine_${dep})
  endforeach()
  if(L_PUBLIC_LIBS)
    target_link_libraries(${target} ${scope} ${L_PUBLIC_LIBS})
  endif()
  if(L_PRIVATE_LIBS)
    target_link_libraries(${target} PRIVATE ${L_PRIVATE_LIBS})
  endif()
  set_property(GLOBAL APPEND_STRING PROPERTY PROBEBAKE_ENGINE_LAYERS "${name}:${L_DEPS}\n")
endfunction()

# errors, executor, SHA-256 (the contract's), host memory, in-memory output files
probebake_engine_layer(base PUBLIC_LIBS Threads::Threads probebake_contract_sha256)
# SH, quadrature, shininess fitting, mip LOD
probebake_engine_layer(math DEPS base PUBLIC_LIBS glm::glm)
# the job description in engine types, its defaults and checks
probebake_engine_layer(job DEPS base math PUBLIC_LIBS nlohmann_json::nlohmann_json)
# cube-map addressing, texel directions and solid angles, sampling, reductions
probebake_engine_layer(cubemap DEPS base PUBLIC_LIBS glm::glm)
# decoding probes and writing EXR
probebake_engine_layer(image DEPS base cubemap job
  PRIVATE_LIBS OpenImageIO::OpenImageIO OpenEXR::OpenEXR OpenEXR::OpenEXRUtil Imath::Imath)
# the float64 reference filters, edge fix-ups, seam metrics, error estimates
probebake_engine_layer(filters DEPS base math job cubemap)
# moment pyramids and gather plans (CPU only)
probebake_engine_layer(hierarchy DEPS base math cubemap filters)
# the OpenCL runtime, its errors, one launch helper and the device filters
probebake_engine_layer(opencl DEPS base math job cubemap filters hierarchy
  PUBLIC_LIBS OpenCL::OpenCL PRIVATE_LIBS probebake_kernels)
# DFG and ambient-BRDF tables
probebake_engine_layer(lut DEPS base math job image)
# the scene planner
probebake_engine_layer(planner DEPS base math job cubemap lut)
# preview renders and their shading error
probebake_engine_layer(preview DEPS base math job cubemap image filters lut opencl
  PRIVATE_LIBS OpenImageIO::OpenImageIO)
# what a bake produces in memory and what it runs on
probebake_engine_layer(result DEPS base math job cubemap image filters lut preview opencl)
# KTX2, DDS, EXR env-map and glTF containers; the BC6H codec, ASTC HDR (libastcenc) and zstd
probebake_engine_layer(containers DEPS base math job cubemap image result
  PRIVATE_LIBS OpenImageIO::OpenImageIO PkgConfig::zstd astcenc::astcenc)
# the bake: stages, Phong-family levels, scene bakes, the cache key text and the manifest
probebake_engine_layer(pipeline
  DEPS base math job cubemap image filters hierarchy opencl lut planner preview result containers)

get_property(layers GLOBAL PROPERTY PROBEBAKE_ENGINE_LAYERS)
file(WRITE ${CMAKE_BINARY_DIR}/engine_layers.txt "${layers}")

# The whole engine, for its users (the service, the commands, tests, bench).
add_library(probebake_engine INTERFACE)
target_link_libraries(probebake_engine INTERFACE probebake_engine_pipeline)
