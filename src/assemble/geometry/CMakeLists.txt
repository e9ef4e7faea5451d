assemble_add_module(geometry
  SOURCES
    assembly.cc
    collision.cc
    congruence.cc
    convex_hull.cc
    mass_properties.cc
    mesh_penetration.cc
    mesh_clean.cc
    penetration.cc
    primitives.cc
    ray_cast.cc
    sampling.cc
    sdf.cc
    triangle_mesh.cc
    winding_number.cc
  PUBLIC_DEPS assemble::common Eigen3::Eigen
  PRIVATE_DEPS fcl OpenVDB::openvdb meshoptimizer::meshoptimizer TBB::tbb Qhull::qhull_r)
