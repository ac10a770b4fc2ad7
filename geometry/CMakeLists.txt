# inhabit_geometry: scenes, navmeshes, paths, walkability maps (and SDFs, later).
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
  DEPS Eigen3::Eigen
  PRIVATE_DEPS CGAL::CGAL assimp::assimp nlohmann_json::nlohmann_json fmt::fmt)
