# gtest_discover_tests flattens a list given as one property value ("unit;torch" reaches ctest as
# LABELS unit torch: the label torch was lost), so a test with several labels repeats the
# property, which ctest adds up: LABELS unit LABELS torch.
function(assemble_label_properties out)
  set(properties "")
  foreach(label IN LISTS ARGN)
    list(APPEND properties LABELS ${label})
  endforeach()
  set(${out} ${properties} PARENT_SCOPE)
endfunction()

# assemble_add_test(NAME SOURCES ... LABELS ... [HEAVY filter]): one GoogleTest executable, tests
# discovered. The tests matching the gtest filter HEAVY also get the label `heavy`: unit tests
# that run the same code as their neighbours on many more inputs (a whole corpus, every state of
# a graph twice). They take seconds here but 10 to 20 times longer under the sanitizers, so CI's
# sanitizer run leaves them out (`-LE 'torch|heavy'`).
function(assemble_add_test name)
  cmake_parse_arguments(ARG "" "HEAVY" "SOURCES;LABELS;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} assemble_test_util GTest::gtest_main)
  assemble_label_properties(labels ${ARG_LABELS})
  if(ARG_HEAVY)
    assemble_label_properties(heavy_labels ${ARG_LABELS} heavy)
    gtest_discover_tests(${name} TEST_FILTER "-${ARG_HEAVY}" PROPERTIES ${labels}
      DISCOVERY_TIMEOUT 60)
    gtest_discover_tests(${name} TEST_FILTER "${ARG_HEAVY}" PROPERTIES ${heavy_labels}
      DISCOVERY_TIMEOUT 60)
  else()
    gtest_discover_tests(${name} PROPERTIES ${labels} DISCOVERY_TIMEOUT 60)
  endif()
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
    geometry/congruence_test.cc
  LABELS unit DEPS assemble::geometry)
assemble_add_test(io_test
  SOURCES io/mesh_reader_test.cc io/assembly_loader_test.cc io/inspect_test.cc
  LABELS unit DEPS assemble::io)
assemble_add_test(cli_test SOURCES cli/cli_test.cc LABELS unit DEPS assemble::io)
add_dependencies(cli_test assemble)
target_compile_definitions(cli_test PRIVATE ASSEMBLE_HAS_LEARN=$<BOOL:${ASSEMBLE_BUILD_LEARN}>)
assemble_add_test(real_assemblies_test SOURCES io/real_assemblies_test.cc LABELS slow
  DEPS assemble::io)
assemble_add_test(physics_test SOURCES physics/push_simulator_test.cc LABELS unit DEPS assemble::physics)
assemble_add_test(physics_slow_test SOURCES physics/push_simulator_slow_test.cc LABELS slow
  DEPS assemble::physics assemble::io)
assemble_add_test(disassembly_test SOURCES disassembly/planner_test.cc LABELS unit
  DEPS assemble::disassembly
  HEAVY "DisassemblyTest.RememberedAttemptsGiveTheSameGraphWithFewerSimulations")
assemble_add_test(real_disassembly_test SOURCES disassembly/real_assemblies_disassembly_test.cc
  LABELS slow DEPS assemble::disassembly assemble::io)
assemble_add_test(contact_test
  SOURCES
    contact/grasp_quality_test.cc
    contact/gripper_test.cc
    contact/grasp_test.cc
    contact/push_test.cc
    contact/contact_planner_test.cc
    contact/contact_check_test.cc
    contact/thin_wall_test.cc
    contact/suction_test.cc
  LABELS unit DEPS assemble::contact assemble::disassembly TBB::tbb)

# The plan writer and the viewer; plan_test leaves a viewer page in viewer_fixture for the
# browser test (Debian chromium + npm playwright-core, see scripts/install-viewer-test-deps.sh;
# skipped with a message when either is missing).
set(ASSEMBLE_VIEWER_FIXTURE ${CMAKE_BINARY_DIR}/tests/viewer_fixture)
add_executable(plan_test plan/plan_test.cc plan/verify_test.cc)
target_link_libraries(plan_test PRIVATE assemble::plan assemble::io nlohmann_json::nlohmann_json
  assemble_test_util GTest::gtest_main)
gtest_discover_tests(plan_test PROPERTIES LABELS unit
  ENVIRONMENT "ASSEMBLE_VIEWER_FIXTURE=${ASSEMBLE_VIEWER_FIXTURE}"
  FIXTURES_SETUP viewer_fixture DISCOVERY_TIMEOUT 60)
set(ASSEMBLE_NODE_MODULES ${CMAKE_BINARY_DIR}/web/node_modules CACHE PATH
  "node_modules with playwright-core for the viewer's browser test")
# `assemble plan` + `assemble verify` end to end; the bundled example's plan is left in
# plan_fixture for the browser test too.
set(ASSEMBLE_PLAN_FIXTURE ${CMAKE_BINARY_DIR}/tests/plan_fixture)
add_executable(plan_cli_test cli/plan_cli_test.cc)
target_link_libraries(plan_cli_test PRIVATE nlohmann_json::nlohmann_json assemble_test_util
  GTest::gtest_main)
add_dependencies(plan_cli_test assemble)
gtest_discover_tests(plan_cli_test TEST_FILTER "PlanCliTest.*" PROPERTIES LABELS unit
  ENVIRONMENT "ASSEMBLE_PLAN_FIXTURE=${ASSEMBLE_PLAN_FIXTURE}" FIXTURES_SETUP plan_fixture
  DISCOVERY_TIMEOUT 60)
gtest_discover_tests(plan_cli_test TEST_FILTER "Shared/*RealPlanTest.*" PROPERTIES LABELS slow
  DISCOVERY_TIMEOUT 60)
find_program(NODE_EXECUTABLE node)
if(NODE_EXECUTABLE)
  foreach(fixture viewer plan)
    add_test(NAME viewer_browser_${fixture}
      COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/viewer/viewer_browser_test.js
              ${CMAKE_BINARY_DIR}/tests/${fixture}_fixture)
    set_tests_properties(viewer_browser_${fixture} PROPERTIES LABELS unit SKIP_RETURN_CODE 77
      ENVIRONMENT "NODE_PATH=${ASSEMBLE_NODE_MODULES}" FIXTURES_REQUIRED ${fixture}_fixture
      TIMEOUT 120)
  endforeach()
endif()
assemble_add_test(motion_test SOURCES motion/resting_test.cc motion/planner_test.cc LABELS unit
  DEPS assemble::motion)
assemble_add_test(real_motion_test SOURCES motion/real_assemblies_motion_test.cc LABELS slow
  DEPS assemble::motion assemble::disassembly assemble::io)
assemble_add_test(dataset_test SOURCES dataset/blueprint_test.cc LABELS unit DEPS assemble::dataset)
assemble_add_test(dataset_reader_test SOURCES dataset/reader_test.cc LABELS unit
  DEPS assemble::dataset)
# The dataset builder: BuilderTest.* are fast, BuilderSlowTest.* enumerate several blueprints
# (and every permutation by hand); the CLI test kills a run and compares 1 process to 2 MPI ranks.
add_executable(dataset_builder_test dataset/builder_test.cc)
target_link_libraries(dataset_builder_test PRIVATE assemble::dataset assemble::io assemble_test_util
  GTest::gtest_main)
gtest_discover_tests(dataset_builder_test TEST_FILTER "BuilderTest.*" PROPERTIES LABELS unit
  DISCOVERY_TIMEOUT 60)
gtest_discover_tests(dataset_builder_test TEST_FILTER "BuilderSlowTest.*" PROPERTIES LABELS slow
  DISCOVERY_TIMEOUT 60)
add_executable(dataset_cli_test dataset/dataset_cli_test.cc)
target_link_libraries(dataset_cli_test PRIVATE assemble::dataset assemble_test_util
  GTest::gtest_main)
add_dependencies(dataset_cli_test assemble)
gtest_discover_tests(dataset_cli_test TEST_FILTER "DatasetCliTest.*" PROPERTIES LABELS unit
  DISCOVERY_TIMEOUT 60)
gtest_discover_tests(dataset_cli_test TEST_FILTER "DatasetCliSlowTest.*" PROPERTIES LABELS slow
  DISCOVERY_TIMEOUT 60)
assemble_add_test(generate_test SOURCES generate/generator_test.cc LABELS unit
  DEPS assemble::generate assemble::io nlohmann_json::nlohmann_json TBB::tbb
  HEAVY "GeneratorTest.PartCountsSpreadFromTwoToAboutTwenty:GeneratorTest.APartBudgetCapsThePartCount:GeneratorTest.CorpusIsTheSameOnOneThreadOrMany")
add_dependencies(generate_test assemble)
assemble_add_test(generate_planner_test SOURCES generate/generate_planner_test.cc LABELS slow
  DEPS assemble::generate assemble::dataset assemble::io)
if(ASSEMBLE_BUILD_LEARN)
  # PAST (libtorch): model shapes and masking, k-NN, features, training, resume, evaluation. One
  # OpenMP thread: on a loaded 2-core machine two spinning threads made these tests 30x slower.
  add_executable(learn_test learn/learn_test.cc)
  target_link_libraries(learn_test PRIVATE assemble::learn assemble_test_util GTest::gtest_main)
  add_dependencies(learn_test assemble)
  gtest_discover_tests(learn_test PROPERTIES LABELS unit LABELS torch ENVIRONMENT "OMP_NUM_THREADS=1"
    DISCOVERY_TIMEOUT 60)
  # The network's internals against plain formulas: includes the learn module's torch header, so it
  # finds Torch itself (as bench_learn does).
  find_package(Torch REQUIRED)
  add_executable(learn_network_test learn/network_test.cc)
  target_link_libraries(learn_network_test PRIVATE assemble::learn ${TORCH_LIBRARIES}
    GTest::gtest_main)
  gtest_discover_tests(learn_network_test PROPERTIES LABELS unit LABELS torch
    ENVIRONMENT "OMP_NUM_THREADS=1" DISCOVERY_TIMEOUT 60)
endif()
