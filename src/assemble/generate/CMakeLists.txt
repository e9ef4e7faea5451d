# OpenCASCADE 7.6 stays private to this module (only cad.cc and families.cc include it).
# Its config has ExactVersion compatibility: asking for "7.6" fails, so no version is given.
# The components that carry the modelling kernels; OpenCASCADE_CXX_FLAGS is deliberately not
# used (it holds -std=c++0x -g -O2). The imported targets carry no include directory.
find_package(OpenCASCADE REQUIRED COMPONENTS FoundationClasses ModelingData ModelingAlgorithms)
assemble_add_module(generate
  SOURCES cad.cc families.cc generator.cc
  PUBLIC_DEPS assemble::geometry
  PRIVATE_DEPS TKernel TKMath TKG2d TKG3d TKGeomBase TKBRep TKGeomAlgo TKTopAlgo TKPrim TKBO
    TKMesh nlohmann_json::nlohmann_json TBB::tbb fmt::fmt)
target_include_directories(assemble_generate SYSTEM PRIVATE ${OpenCASCADE_INCLUDE_DIR})
