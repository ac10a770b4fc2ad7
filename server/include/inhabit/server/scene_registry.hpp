#pragma once
// The server's scenes: requests name a scene by a path relative to the scene root; each scene is
// loaded and its navmeshes built once, then shared by every request (thread-safe). Nothing
// outside the root can be named.
#include <inhabit/geometry/affordance.hpp>
#include <inhabit/geometry/navmesh.hpp>
#include <inhabit/geometry/scene.hpp>
#include <inhabit/geometry/sdf.hpp>
#include <inhabit/idl/Service.h>
#include <inhabit/motion/sequence.hpp>

#include <chrono>
#include <filesystem>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace inhabit::server {

struct LoadedScene {
    std::string id;
    geometry::Scene scene;
    geometry::SceneNavmeshes navmeshes;
    /// Signed distance fields of the objects a body can sit or lie on, by object id.
    std::map<std::string, geometry::SdfGrid> sdfs;
    double load_seconds = 0;
    bool navmeshes_from_disk = false; ///< read from the on-disk cache instead of built
    std::size_t sdfs_from_disk = 0;
    /// Where a body can sit or lie on each interactable object, from its geometry (found at load).
    std::map<std::string, geometry::Affordances> found;
    /// What can be done on an object: "sit", "lie" (interactable objects only).
    std::vector<std::string> affordances(const geometry::SceneObject& o) const;
    const geometry::SceneObject* find(const std::string& object_id) const { return scene.find(object_id); }
    /// Where a body walking to the object stops: 0.7 m in front of its best goal body (seated, or
    /// lying), or else the walkable point closest to the centre of its footprint (loose navmesh).
    Eigen::Vector2d approach(const geometry::SceneObject& o) const;
    /// The scene as the motion sequences see it (pointers into this scene).
    motion::ActivityScene activity_scene() const;
};

struct RegistryOptions {
    double loose_radius = 0.2, tight_radius = 0.05;
    /// Where navmeshes (navmesh/) and SDFs (sdf/) are kept across restarts; empty: memory only.
    std::filesystem::path cache_dir;
    int sdf_resolution = 64; ///< samples along an object's longest axis; 0: no SDFs
};

/// A scene, or why not (code + a message a user can act on).
struct SceneLookup {
    std::shared_ptr<const LoadedScene> scene;
    msg::ErrorCode error = msg::NONE;
    std::string message;
    bool from_cache = false;
    bool ok() const { return scene != nullptr; }
};

class SceneRegistry {
public:
    /// Throws std::invalid_argument if the root is not a directory.
    explicit SceneRegistry(std::filesystem::path root, RegistryOptions options = {});

    /// Loads the scene once (concurrent callers wait for the same load); failures are not
    /// remembered, so a fixed file can be loaded by the next request.
    SceneLookup get(const std::string& scene_id);
    /// The manifests (.json) under the root, as they are named there (at most
    /// msg::MAX_SCENES_LISTED; rescanned at most every 10 s). Single-file rooms (.glb, .gltf, .obj,
    /// .ply, .fbx) can be named too but are not listed: such files are usually object meshes of a
    /// manifest.
    std::vector<std::string> available() const;
    std::size_t loaded() const;
    /// The ids of the scenes in memory (loaded and ready).
    std::vector<std::string> loaded_ids() const;
    const std::filesystem::path& root() const { return root_; }

private:
    std::filesystem::path root_;
    RegistryOptions options_;
    mutable std::mutex mutex_;
    std::map<std::string, std::shared_future<std::shared_ptr<const LoadedScene>>> scenes_;
    mutable std::mutex listing_mutex_;
    mutable std::vector<std::string> listing_;
    mutable std::optional<std::chrono::steady_clock::time_point> listed_at_;
};

/// The SceneInfo reply for a loaded scene.
msg::SceneInfo scene_info(const LoadedScene& s, const std::string& request_id, bool from_cache);

} // namespace inhabit::server
