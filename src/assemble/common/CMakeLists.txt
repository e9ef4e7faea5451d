assemble_add_module(common
  SOURCES error.cc log.cc progress.cc
  PUBLIC_DEPS fmt::fmt
  PRIVATE_DEPS spdlog::spdlog)
