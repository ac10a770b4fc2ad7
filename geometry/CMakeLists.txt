# inhabit_geometry: scenes, navmeshes, paths, walkability maps, signed distance fields.
# The CGAL translation units (navmesh_regions, navmesh_triangulate) are the slow ones to compile.
inhabit_library(inhabit_geometry
  SOURCES
    src/mesh.cpp
    src/scene.cpp
    src/navmesh.cpp
    src/navmesh_regions.cpp
    src/navmesh_triangulate.cpp
    src/path.cpp
    src/walkability.cpp
    src/furniture.cpp
    src/procedural.cpp
    src/scene_io.cpp
    src/assets.cpp
    src/sdf.cpp
    src/sdf_cache.cpp
    src/navmesh_cache.cpp
    src/affordance.cpp
    src/atomic_file.cpp
    src/winding_number.cpp
  DEPS Eigen3::Eigen
  PRIVATE_DEPS CGAL::CGAL fcl assimp::assimp nlohmann_json::nlohmann_json fmt::fmt)
