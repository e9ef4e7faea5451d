# libFuzzer targets, clang only. scripts/fuzz.sh configures, builds and runs them.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "ASSEMBLE_BUILD_FUZZ needs clang for libFuzzer (configure with "
                      "CC=clang CXX=clang++ in a fresh build folder)")
endif()

# The project's own libraries get coverage instrumentation and the sanitizers too, so that
# libFuzzer is guided by edges inside io and geometry and ASan/UBSan check them. Third-party
# libraries (assimp, tinyobjloader, FCL, OpenVDB) are Debian's uninstrumented builds.
set(_assemble_fuzz_sanitizers
  -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
target_compile_options(assemble_build_flags INTERFACE
  -fsanitize=fuzzer-no-link ${_assemble_fuzz_sanitizers})
target_link_options(assemble_build_flags INTERFACE -fsanitize=address,undefined)

function(assemble_add_fuzzer name)
  add_executable(${name} ${name}.cc fuzz_util.cc)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE assemble::io assemble_build_flags)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
endfunction()

assemble_add_fuzzer(fuzz_mesh_reader)
assemble_add_fuzzer(fuzz_manifest)
