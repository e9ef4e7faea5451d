assemble_add_module(common
  SOURCES error.cc interrupt.cc log.cc progress.cc
  PUBLIC_DEPS fmt::fmt
  PRIVATE_DEPS spdlog::spdlog)
