assemble_add_module(disassembly
  SOURCES cage.cc contact_check.cc planner.cc removal.cc
  PUBLIC_DEPS assemble::geometry assemble::contact
  PRIVATE_DEPS assemble::physics TBB::tbb)
