assemble_add_module(dataset
  SOURCES blueprint.cc
  PUBLIC_DEPS assemble::geometry assemble::disassembly
  PRIVATE_DEPS fmt::fmt)
