assemble_add_module(physics SOURCES push_simulator.cc PUBLIC_DEPS assemble::geometry PRIVATE_DEPS TBB::tbb)
