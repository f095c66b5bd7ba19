# probebake_bench: times the default profiles on a 256-face probe and prints time against relative
# RMS error per level, with the float64 reference and Filament's cmgen as baselines (docs/opencl.md).
add_executable(probebake_bench probe_bench.cpp)
target_compile_options(probebake_bench PRIVATE ${PROBEBAKE_WARNINGS})
target_link_libraries(probebake_bench PRIVATE probebake_engine)
