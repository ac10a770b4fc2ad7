#pragma once
// A scene's two navmeshes on disk: one versioned, checksummed binary file per (scene geometry,
// radii, build options), named by a hash of all of it, so the server builds a scene's navmeshes
// once across restarts. A missing, stale or damaged file is rebuilt and rewritten.
#include <inhabit/geometry/navmesh.hpp>
#include <inhabit/geometry/scene.hpp>

#include <cstdint>
#include <filesystem>
#include <string>

namespace inhabit::geometry {

/// Bumped whenever the file layout or the navmesh builder changes; older files are then stale.
inline constexpr std::uint32_t navmesh_file_version = 1;

/// $INHABIT_CACHE_DIR, then $XDG_CACHE_HOME/inhabit, then ~/.cache/inhabit, then the temp folder.
std::filesystem::path default_cache_directory();

/// Hash of everything the navmeshes depend on: every object's mesh, the floor outlines, the radii
/// and the build options.
std::uint64_t navmesh_cache_key(const Scene& scene, double loose_radius, double tight_radius,
                                const NavmeshConfig& base);

void write_navmesh_file(const std::filesystem::path& file, const SceneNavmeshes& navmeshes,
                        std::uint64_t key);
/// Throws GeometryError saying what is wrong: unreadable, another version or key, truncated, damaged.
SceneNavmeshes read_navmesh_file(const std::filesystem::path& file, std::uint64_t expected_key);

struct NavmeshCacheResult {
    SceneNavmeshes navmeshes;
    bool loaded = false; ///< from a valid file
    std::string reason;  ///< why a file was not used or not written (empty when all went well)
    std::filesystem::path file;
    double seconds = 0.0;
};

/// The scene's navmeshes from `directory` when a valid file is there, else built and written.
/// A cache that cannot be written is not an error (`reason` says so).
NavmeshCacheResult cached_scene_navmeshes(const Scene& scene, double loose_radius, double tight_radius,
                                          const std::filesystem::path& directory,
                                          const NavmeshConfig& base = {});

} // namespace inhabit::geometry
