#pragma once
// Reading and writing scenes: any format assimp reads (glb/gltf, obj, ply, fbx, stl, dae), scene
// manifests (JSON) that compose a scene from files and generators, and export to .glb/.ply/.obj.
// Internally everything is z-up metres with the floor at z = 0.
#include <inhabit/geometry/scene.hpp>

#include <filesystem>
#include <optional>

namespace inhabit::geometry {

enum class UpAxis { z, y };

struct MeshLoadOptions {
    UpAxis up = UpAxis::z;     ///< glTF is +Y up; most scans are +Z up
    double scale = 1.0;        ///< file units → metres
    bool recentre = false;     ///< centre the bounds in xy at the origin and put the bottom at z = 0
    double max_extent = 200.0; ///< [m] after scaling; larger is rejected as a unit mistake
};

struct LoadedMesh {
    TriangleMesh mesh;
    MeshCleanReport cleaned;
    std::size_t meshes_in_file = 0;
};

/// Loads every mesh of a file (node transforms applied) into one triangle mesh, z-up metres.
/// Throws GeometryError naming the file on any problem (missing, unsupported, truncated, empty,
/// non-finite vertices, absurd size).
LoadedMesh load_mesh_file(const std::filesystem::path& file, const MeshLoadOptions& options = {});

/// Height of the lowest large upward-facing surface (>= min_area m^2 within a 2 cm band), or
/// nullopt when there is none.
std::optional<double> detect_floor_height(const TriangleMesh& mesh, double min_area = 1.0);

struct SceneFileOptions {
    MeshLoadOptions mesh;
    std::optional<double> floor_height; ///< given; otherwise detected, else the lowest point
};

/// A whole room in one file: one object per mesh node, category "room" for the largest and
/// "other" for the rest; floor moved to z = 0.
Scene load_scene_file(const std::filesystem::path& file, const SceneFileOptions& options = {});

/// Loads a JSON manifest. Object files are resolved relative to the manifest and must stay
/// inside scene_root (no ".." escapes, no absolute paths outside it).
Scene load_manifest(const std::filesystem::path& manifest, const std::filesystem::path& scene_root);

/// Writes all objects to one file; the format follows the extension (.glb, .gltf, .ply, .obj, .stl).
void export_scene(const Scene& scene, const std::filesystem::path& file);

} // namespace inhabit::geometry
