# Two binaries from the same verbs. `assemble` carries no libtorch (loading it costs about 0.8 s
# of every start); `assemble-learn` is the same front end with the learned sequencer in process,
# and `assemble` hands `train`, `eval` and `plan --sequencer past|past-verified` to it
# (learn_handoff.h). main.cc and plan_command.cc are compiled once for each.
add_library(assemble_cli_verbs OBJECT contacts_command.cc dataset_command.cc
  disassemble_command.cc generate_command.cc inspect_command.cc verify_command.cc
  learn_handoff.cc)
target_link_libraries(assemble_cli_verbs PUBLIC assemble::io assemble::disassembly
  assemble::contact assemble::plan assemble::dataset assemble::generate CLI11::CLI11
  assemble_build_flags)

add_executable(assemble main.cc plan_command.cc)
target_link_libraries(assemble PRIVATE assemble_cli_verbs)
target_compile_definitions(assemble PRIVATE ASSEMBLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ASSEMBLE_LEARN_IN_PROCESS=0)
set_target_properties(assemble PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

if(ASSEMBLE_BUILD_LEARN)
  add_executable(assemble-learn main.cc plan_command.cc learn_command.cc)
  target_link_libraries(assemble-learn PRIVATE assemble_cli_verbs assemble::learn)
  target_compile_definitions(assemble-learn PRIVATE ASSEMBLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    ASSEMBLE_LEARN_IN_PROCESS=1)
  set_target_properties(assemble-learn PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
  # `assemble` runs assemble-learn for the learned verbs: build it whenever assemble is built.
  add_dependencies(assemble assemble-learn)
endif()
