# PAST (the learned sequence level). The only module that includes torch, in two translation units
# (model.cc, trainer.cc; ~20 s and 1.1 GB each to compile); its public headers are torch-free.
# libtorch's thread count defaults to 1 and its allocations page-fault heavily under glibc malloc:
# the module sets the threads itself and links tcmalloc (see ../shared/DEPENDENCIES.md Part 1 §5).
find_package(Torch REQUIRED)
# Not under the sanitizers: AddressSanitizer brings its own allocator, and two malloc
# replacements in one process do not mix.
set(_assemble_tcmalloc "")
if(NOT ASSEMBLE_SANITIZE)
  find_library(ASSEMBLE_TCMALLOC_LIB NAMES libtcmalloc_minimal.so.4 tcmalloc_minimal REQUIRED)
  set(_assemble_tcmalloc ${ASSEMBLE_TCMALLOC_LIB})
endif()
assemble_add_module(learn
  SOURCES config.cc features.cc model.cc trainer.cc report.cc eval.cc past_sequencer.cc
  PUBLIC_DEPS assemble::dataset assemble::plan assemble::disassembly assemble::contact
    assemble::common
  PRIVATE_DEPS assemble::io ${_assemble_tcmalloc} ${TORCH_LIBRARIES} nlohmann_json::nlohmann_json
    fmt::fmt)
