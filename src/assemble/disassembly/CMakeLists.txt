assemble_add_module(disassembly
  SOURCES planner.cc removal.cc
  PUBLIC_DEPS assemble::geometry
  PRIVATE_DEPS assemble::physics TBB::tbb)
