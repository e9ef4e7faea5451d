assemble_add_module(contact
  SOURCES
    contact_planner.cc
    grasp.cc
    grasp_quality.cc
    gripper.cc
    push.cc
    suction.cc
    tools.cc
  PUBLIC_DEPS assemble::geometry
  PRIVATE_DEPS TBB::tbb Qhull::qhull_r NLopt::nlopt nlohmann_json::nlohmann_json Boost::headers)
