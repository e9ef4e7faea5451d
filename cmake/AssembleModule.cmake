# Shared compile settings and the one-target-per-module helper.

add_library(assemble_build_flags INTERFACE)
target_compile_options(assemble_build_flags INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wnon-virtual-dtor>
  $<$<CXX_COMPILER_ID:GNU>:-Wshadow=local>)
if(ASSEMBLE_WERROR)
  target_compile_options(assemble_build_flags INTERFACE -Werror)
endif()
if(ASSEMBLE_SANITIZE)
  target_compile_options(assemble_build_flags INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(assemble_build_flags INTERFACE -fsanitize=address,undefined)
endif()

# assemble_add_module(NAME SOURCES ... PUBLIC_DEPS ... PRIVATE_DEPS ...)
# Creates the static library assemble_<NAME> with the alias assemble::<NAME>.
function(assemble_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(assemble_${name} STATIC ${ARG_SOURCES})
  add_library(assemble::${name} ALIAS assemble_${name})
  target_include_directories(assemble_${name} PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(assemble_${name}
    PUBLIC ${ARG_PUBLIC_DEPS} assemble_build_flags
    PRIVATE ${ARG_PRIVATE_DEPS})
endfunction()
