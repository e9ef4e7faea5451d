# The viewer's page and script are compiled in (generated viewer_assets.cc), so the binary writes
# them wherever it runs; three.js is copied from Debian's libjs-three at run time.
set(ASSEMBLE_THREE_JS_DIR "/usr/share/javascript/three" CACHE PATH
    "three.js r111 (Debian libjs-three) for the plan viewer")
set(viewer_assets_cc ${CMAKE_CURRENT_BINARY_DIR}/viewer_assets.cc)
add_custom_command(
  OUTPUT ${viewer_assets_cc}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${viewer_assets_cc}
          -DINDEX_HTML=${CMAKE_CURRENT_SOURCE_DIR}/viewer/index.html
          -DVIEWER_JS=${CMAKE_CURRENT_SOURCE_DIR}/viewer/viewer.js
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_viewer.cmake
  DEPENDS viewer/index.html viewer/viewer.js embed_viewer.cmake
  COMMENT "Embedding the plan viewer")
assemble_add_module(plan
  SOURCES pipeline.cc plan.cc verify.cc viewer.cc ${viewer_assets_cc}
  PUBLIC_DEPS assemble::geometry assemble::contact assemble::disassembly assemble::motion
  PRIVATE_DEPS assemble::io nlohmann_json::nlohmann_json TBB::tbb)
target_compile_definitions(assemble_plan PRIVATE ASSEMBLE_THREE_JS_DIR="${ASSEMBLE_THREE_JS_DIR}")
