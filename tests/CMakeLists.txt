# assemble_add_test(NAME SOURCES ... LABELS ...): one GoogleTest executable, tests discovered.
function(assemble_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LABELS;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} assemble_test_util GTest::gtest_main)
  gtest_discover_tests(${name} PROPERTIES LABELS "${ARG_LABELS}" DISCOVERY_TIMEOUT 60)
endfunction()

add_library(assemble_test_util STATIC test_util.cc)
target_include_directories(assemble_test_util PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(assemble_test_util PUBLIC assemble::geometry GTest::gtest)
target_compile_definitions(assemble_test_util PUBLIC
  ASSEMBLE_ASSEMBLIES_DIR="${ASSEMBLE_ASSEMBLIES_DIR}"
  ASSEMBLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ASSEMBLE_BINARY="$<TARGET_FILE:assemble>")

assemble_add_test(common_test SOURCES common/rng_test.cc common/progress_test.cc
  LABELS unit DEPS assemble::common)
assemble_add_test(geometry_test
  SOURCES
    geometry/mesh_clean_test.cc
    geometry/mass_properties_test.cc
    geometry/sampling_test.cc
    geometry/collision_test.cc
    geometry/sdf_test.cc
    geometry/assembly_test.cc
  LABELS unit DEPS assemble::geometry)
assemble_add_test(io_test
  SOURCES io/mesh_reader_test.cc io/assembly_loader_test.cc io/inspect_test.cc
  LABELS unit DEPS assemble::io)
assemble_add_test(cli_test SOURCES cli/cli_test.cc LABELS unit DEPS assemble::io)
add_dependencies(cli_test assemble)
assemble_add_test(real_assemblies_test SOURCES io/real_assemblies_test.cc LABELS slow
  DEPS assemble::io)
assemble_add_test(physics_test SOURCES physics/push_simulator_test.cc LABELS unit DEPS assemble::physics)
assemble_add_test(physics_slow_test SOURCES physics/push_simulator_slow_test.cc LABELS slow
  DEPS assemble::physics assemble::io)
assemble_add_test(disassembly_test SOURCES disassembly/planner_test.cc LABELS unit
  DEPS assemble::disassembly)
assemble_add_test(real_disassembly_test SOURCES disassembly/real_assemblies_disassembly_test.cc
  LABELS slow DEPS assemble::disassembly assemble::io)
