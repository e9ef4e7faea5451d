# Writes OUTPUT: a C++ file defining the viewer's page and script as raw string literals.
file(READ ${INDEX_HTML} index_html)
file(READ ${VIEWER_JS} viewer_js)
foreach(text index_html viewer_js)
  string(FIND "${${text}}" ")ASSEMBLE_VIEWER\"" clash)
  if(NOT clash EQUAL -1)
    message(FATAL_ERROR "${text} contains the raw-string delimiter")
  endif()
endforeach()
file(WRITE ${OUTPUT}
  "// Generated from src/assemble/plan/viewer by embed_viewer.cmake; do not edit.\n"
  "namespace assemble::plan {\n"
  "extern const char* const kViewerIndexHtml;\n"
  "extern const char* const kViewerJs;\n"
  "const char* const kViewerIndexHtml = R\"ASSEMBLE_VIEWER(${index_html})ASSEMBLE_VIEWER\";\n"
  "const char* const kViewerJs = R\"ASSEMBLE_VIEWER(${viewer_js})ASSEMBLE_VIEWER\";\n"
  "}  // namespace assemble::plan\n")
