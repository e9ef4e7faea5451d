# HDF5 (C++ API over the C library; both targets must be linked, DEPENDENCIES.md Part 2 §7) and
# MPI stay private to this module: no public header includes them. MPI is optional: without it
# `assemble dataset` runs in one process only.
find_package(HDF5 REQUIRED COMPONENTS C CXX)
find_package(MPI COMPONENTS C)
assemble_add_module(dataset
  SOURCES blueprint.cc builder.cc mpi_driver.cc reader.cc shard.cc writer.cc
  PUBLIC_DEPS assemble::geometry assemble::disassembly
  PRIVATE_DEPS assemble::io fmt::fmt nlohmann_json::nlohmann_json TBB::tbb hdf5::hdf5_cpp
    hdf5::hdf5)
if(MPI_C_FOUND)
  target_link_libraries(assemble_dataset PRIVATE MPI::MPI_C)
  # mpi.h seen from C++ pulls in the deprecated C++ bindings (libmpi_cxx) unless told not to.
  target_compile_definitions(assemble_dataset PRIVATE ASSEMBLE_HAVE_MPI=1 OMPI_SKIP_MPICXX=1
    MPICH_SKIP_MPICXX=1)
endif()
