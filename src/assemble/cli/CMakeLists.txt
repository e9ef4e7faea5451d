add_executable(assemble main.cc contacts_command.cc dataset_command.cc disassemble_command.cc
  generate_command.cc inspect_command.cc learn_command.cc plan_command.cc verify_command.cc)
target_link_libraries(assemble PRIVATE assemble::io assemble::disassembly assemble::contact
  assemble::plan assemble::dataset assemble::generate assemble::learn CLI11::CLI11
  assemble_build_flags)
set_target_properties(assemble PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_compile_definitions(assemble PRIVATE ASSEMBLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
