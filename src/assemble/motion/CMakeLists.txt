# OMPL 1.5's config defines variables only (no imported target); its headers and libraries stay
# private to this module (OMPL_LIBRARIES names Boost serialization / filesystem / system and ODE).
find_package(ompl REQUIRED)
assemble_add_module(motion
  SOURCES path_check.cc planner.cc resting.cc scene.cc
  PUBLIC_DEPS assemble::geometry
  PRIVATE_DEPS ${OMPL_LIBRARIES} TBB::tbb)
target_include_directories(assemble_motion SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
