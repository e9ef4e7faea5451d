# bench_load: load + derived-geometry timings and memory per real assembly, as a Markdown table.
# bench_geometry: Google Benchmark micro-benchmarks on generated shapes.
cmake_path(ABSOLUTE_PATH ASSEMBLE_ASSEMBLIES_DIR NORMALIZE OUTPUT_VARIABLE _assemble_assemblies_dir)

add_library(assemble_bench_util STATIC bench_util.cc)
target_include_directories(assemble_bench_util PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(assemble_bench_util PRIVATE assemble_build_flags)

add_executable(bench_load bench_load.cc)
target_link_libraries(bench_load PRIVATE assemble::io assemble_bench_util TBB::tbb assemble_build_flags)

add_executable(bench_disassembly bench_disassembly.cc)
target_link_libraries(bench_disassembly PRIVATE
  assemble::io assemble::disassembly assemble_bench_util TBB::tbb assemble_build_flags)
target_compile_definitions(bench_disassembly PRIVATE
  ASSEMBLE_ASSEMBLIES_DIR="${_assemble_assemblies_dir}")
target_compile_definitions(bench_load PRIVATE
  ASSEMBLE_ASSEMBLIES_DIR="${_assemble_assemblies_dir}"
  ASSEMBLE_BUILD_TYPE="$<CONFIG>")

add_executable(bench_geometry bench_geometry.cc)
target_link_libraries(bench_geometry PRIVATE
  assemble::geometry benchmark::benchmark_main assemble_build_flags)

set_target_properties(bench_load bench_disassembly bench_geometry PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)

if(ASSEMBLE_BUILD_TESTS)
  add_test(NAME bench_geometry_smoke COMMAND bench_geometry --benchmark_min_time=0.01)
  add_test(NAME bench_load_smoke COMMAND bench_load ${PROJECT_SOURCE_DIR}/examples/beam)
  add_test(NAME bench_disassembly_smoke COMMAND bench_disassembly --time-limit 60
           ${PROJECT_SOURCE_DIR}/examples/beam)
  set_tests_properties(bench_geometry_smoke bench_load_smoke bench_disassembly_smoke
                       PROPERTIES LABELS bench)
endif()
