# bench_load: load + derived-geometry timings and memory per real assembly, as a Markdown table.
# bench_contact: the contact level per real assembly and part (pairs, ε, grasp / push / none, times).
# bench_geometry: Google Benchmark micro-benchmarks on generated shapes.
# bench_plan: the whole plan per real assembly (complete steps, time per level, memory, check).
# bench_generate: procedural blueprints per family, generation time and the planner's enumeration on them.
# bench_sdf: each real part's signed distance field, from every triangle and simplified.
# bench_motion: the motion level per real assembly (motions found, RRT time per part, path lengths).
cmake_path(ABSOLUTE_PATH ASSEMBLE_ASSEMBLIES_DIR NORMALIZE OUTPUT_VARIABLE _assemble_assemblies_dir)

add_library(assemble_bench_util STATIC bench_util.cc)
target_include_directories(assemble_bench_util PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(assemble_bench_util PUBLIC CLI11::CLI11 PRIVATE fmt::fmt TBB::tbb
  assemble_build_flags)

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

add_executable(bench_contact bench_contact.cc)
target_link_libraries(bench_contact PRIVATE
  assemble::io assemble::disassembly assemble::contact assemble_bench_util TBB::tbb assemble_build_flags)
target_compile_definitions(bench_contact PRIVATE ASSEMBLE_ASSEMBLIES_DIR="${_assemble_assemblies_dir}")

add_executable(bench_motion bench_motion.cc)
target_link_libraries(bench_motion PRIVATE
  assemble::io assemble::disassembly assemble::motion assemble_bench_util assemble_build_flags)
target_compile_definitions(bench_motion PRIVATE ASSEMBLE_ASSEMBLIES_DIR="${_assemble_assemblies_dir}")
set_target_properties(bench_motion PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)

add_executable(bench_plan bench_plan.cc)
target_link_libraries(bench_plan PRIVATE assemble::io assemble::plan assemble_bench_util TBB::tbb
  assemble_build_flags)
target_compile_definitions(bench_plan PRIVATE ASSEMBLE_ASSEMBLIES_DIR="${_assemble_assemblies_dir}")

add_executable(bench_generate bench_generate.cc)
target_link_libraries(bench_generate PRIVATE assemble::generate assemble::io assemble::disassembly
  assemble_bench_util TBB::tbb assemble_build_flags)

add_executable(bench_geometry bench_geometry.cc)
target_link_libraries(bench_geometry PRIVATE
  assemble::geometry benchmark::benchmark_main assemble_build_flags)

set_target_properties(bench_load bench_disassembly bench_contact bench_plan bench_geometry bench_generate PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)

# bench_dataset: storage layouts and `assemble dataset` blueprints/s (per thread).
add_executable(bench_dataset bench_dataset.cc)
target_link_libraries(bench_dataset PRIVATE assemble::dataset assemble_bench_util assemble_build_flags)
target_compile_definitions(bench_dataset PRIVATE ASSEMBLE_ASSEMBLIES_DIR="${_assemble_assemblies_dir}"
  ASSEMBLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(bench_dataset PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)

if(ASSEMBLE_BUILD_TESTS)
  add_test(NAME bench_dataset_smoke COMMAND bench_dataset --time-limit 60
           ${PROJECT_SOURCE_DIR}/examples/beam)
  set_tests_properties(bench_dataset_smoke PROPERTIES LABELS bench)
  add_test(NAME bench_geometry_smoke COMMAND bench_geometry --benchmark_min_time=0.01)
  add_test(NAME bench_load_smoke COMMAND bench_load ${PROJECT_SOURCE_DIR}/examples/beam)
  add_test(NAME bench_sdf_smoke COMMAND bench_sdf ${PROJECT_SOURCE_DIR}/examples/beam)
  add_test(NAME bench_disassembly_smoke COMMAND bench_disassembly --time-limit 60
           ${PROJECT_SOURCE_DIR}/examples/beam)
  add_test(NAME bench_contact_smoke COMMAND bench_contact --time-limit 60
           ${PROJECT_SOURCE_DIR}/examples/beam)
  add_test(NAME bench_motion_smoke COMMAND bench_motion --time-limit 60
           ${PROJECT_SOURCE_DIR}/examples/beam)
  add_test(NAME bench_plan_smoke COMMAND bench_plan --time-limit 60
           ${PROJECT_SOURCE_DIR}/examples/beam)
  add_test(NAME bench_generate_smoke COMMAND bench_generate --per-family 1 --max-parts 4 box)
  # A bad command line is refused with CLI11's message and exit 2 (not an uncaught exception).
  add_test(NAME bench_plan_bad_command_line
           COMMAND sh -c "\"$<TARGET_FILE:bench_plan>\" --time-limit soon; test \$? -eq 2")
  # So is a hidden per-row value typed by hand that is not a number.
  add_test(NAME bench_motion_bad_row_value
           COMMAND sh -c "\"$<TARGET_FILE:bench_motion>\" --row x 1 -3; test \$? -eq 2")
  set_tests_properties(bench_plan_bad_command_line bench_motion_bad_row_value PROPERTIES
                       LABELS bench)
  set_tests_properties(bench_motion_smoke bench_plan_smoke bench_generate_smoke PROPERTIES LABELS bench)
  set_tests_properties(bench_geometry_smoke bench_load_smoke bench_sdf_smoke bench_disassembly_smoke
                       bench_contact_smoke PROPERTIES LABELS bench)
endif()

if(ASSEMBLE_BUILD_LEARN)
  # bench_learn: PAST forward / backward ms per batch and CT for the small and paper configurations;
  # --train-demo trains and evaluates the small one on synthetic primitive assemblies. It uses the
  # learn module's internal torch header, so it finds Torch itself.
  find_package(Torch REQUIRED)
  add_executable(bench_learn bench_learn.cc)
  target_link_libraries(bench_learn PRIVATE assemble::learn assemble_bench_util ${TORCH_LIBRARIES}
    assemble_build_flags)
  set_target_properties(bench_learn PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
  if(ASSEMBLE_BUILD_TESTS)
    add_test(NAME bench_learn_smoke COMMAND bench_learn --small)
    set_tests_properties(bench_learn_smoke PROPERTIES LABELS bench ENVIRONMENT OMP_NUM_THREADS=1)
  endif()
endif()

add_executable(bench_sdf bench_sdf.cc)
target_link_libraries(bench_sdf PRIVATE assemble::io assemble_bench_util TBB::tbb assemble_build_flags)
target_compile_definitions(bench_sdf PRIVATE ASSEMBLE_ASSEMBLIES_DIR="${_assemble_assemblies_dir}")
