#include <inhabit/geometry/navmesh_cache.hpp>
#include <inhabit/geometry/scene_io.hpp>
#include <inhabit/geometry/sdf_cache.hpp>
#include <inhabit/idl/Heartbeat.h>
#include <inhabit/server/scene_registry.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <optional>
#include <stdexcept>
#include <system_error>
#include <variant>

namespace inhabit::server {

namespace fs = std::filesystem;

namespace {

const std::vector<std::string> scene_extensions{".json", ".glb", ".gltf", ".obj", ".ply", ".fbx"};

bool is_scene_file(const fs::path& p)
{
    std::string ext = p.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return std::find(scene_extensions.begin(), scene_extensions.end(), ext) != scene_extensions.end();
}

// The scene's file if `id` names one inside the root; else the reason.
std::variant<fs::path, SceneLookup> resolve(const fs::path& root, const std::string& id)
{
    auto fail = [](msg::ErrorCode c, std::string m) {
        SceneLookup l;
        l.error = c;
        l.message = std::move(m);
        return l;
    };
    if (id.empty()) {
        return fail(msg::UNKNOWN_SCENE,
                    "no scene id given: name a scene file relative to the server's scene root");
    }
    if (id.size() > msg::MAX_ID_LENGTH) {
        return fail(msg::BAD_REQUEST,
                    fmt::format("scene id of {} characters (at most {})", id.size(), msg::MAX_ID_LENGTH));
    }
    const fs::path rel(id);
    if (rel.is_absolute() ||
        std::any_of(rel.begin(), rel.end(), [](const fs::path& part) { return part == ".."; })) {
        return fail(
            msg::SCENE_OUTSIDE_ROOT,
            fmt::format("scene '{}' is outside the scene root: give a path relative to it without '..'", id));
    }
    std::error_code ec;
    const fs::path file = fs::weakly_canonical(root / rel, ec);
    const auto [end, _] = std::mismatch(root.begin(), root.end(), file.begin(), file.end());
    if (ec || end != root.end()) { // a symbolic link may still point out of the root
        return fail(msg::SCENE_OUTSIDE_ROOT, fmt::format("scene '{}' resolves outside the scene root", id));
    }
    if (!fs::is_regular_file(file, ec) || !is_scene_file(file)) {
        return fail(
            msg::UNKNOWN_SCENE,
            fmt::format("no scene '{}' under the scene root (ask for the scene list; manifests are .json)",
                        id));
    }
    return file;
}

} // namespace

std::vector<std::string> LoadedScene::affordances(const geometry::SceneObject& o) const
{
    std::vector<std::string> a;
    const auto it = found.find(o.id);
    if (!o.interactable || it == found.end()) {
        return a;
    }
    for (const auto action : {geometry::Action::sit, geometry::Action::lie}) {
        if (it->second.can(action)) {
            a.emplace_back(geometry::to_string(action));
        }
    }
    return a;
}

motion::ActivityScene LoadedScene::activity_scene() const
{
    motion::ActivityScene a;
    a.navmeshes = &navmeshes;
    for (const geometry::SceneObject& o : scene.objects) {
        motion::ActivityObject obj;
        obj.id = o.id;
        const geometry::AABB b = o.mesh.bounds();
        obj.centre = ((b.min + b.max) / 2).head<2>();
        if (const auto s = sdfs.find(o.id); s != sdfs.end()) {
            obj.sdf = &s->second;
        }
        if (const auto f = found.find(o.id); f != found.end() && o.interactable) {
            obj.affordances = &f->second;
        }
        a.objects.push_back(std::move(obj));
    }
    return a;
}

Eigen::Vector2d LoadedScene::approach(const geometry::SceneObject& o) const
{
    static const motion::BodyModel body; // goal bodies of the default body place the approach
    const motion::ActivityScene a = activity_scene();
    return motion::approach_point(body, navmeshes, *a.find(o.id));
}

SceneRegistry::SceneRegistry(fs::path root, RegistryOptions options) : options_(options)
{
    std::error_code ec;
    root_ = fs::weakly_canonical(root, ec);
    if (ec || !fs::is_directory(root_)) {
        throw std::invalid_argument(fmt::format("scene root '{}' is not a directory", root.string()));
    }
}

SceneLookup SceneRegistry::get(const std::string& scene_id)
{
    auto resolved = resolve(root_, scene_id);
    if (auto* failure = std::get_if<SceneLookup>(&resolved)) {
        return std::move(*failure);
    }
    const fs::path file = std::get<fs::path>(resolved);
    const std::string key = fs::relative(file, root_).generic_string();
    std::shared_future<std::shared_ptr<const LoadedScene>> pending;
    std::promise<std::shared_ptr<const LoadedScene>> promise;
    bool load_here = false;
    {
        const std::lock_guard lock(mutex_);
        if (const auto it = scenes_.find(key); it != scenes_.end()) {
            pending = it->second;
        } else {
            pending = promise.get_future().share();
            scenes_.emplace(key, pending);
            load_here = true;
        }
    }
    SceneLookup out;
    if (load_here) {
        try {
            const auto t0 = std::chrono::steady_clock::now();
            auto s = std::make_shared<LoadedScene>();
            s->id = key;
            s->scene = file.extension() == ".json" ? geometry::load_manifest(file, root_)
                                                   : geometry::load_scene_file(file);
            if (options_.cache_dir.empty()) {
                s->navmeshes =
                    geometry::build_scene_navmeshes(s->scene, options_.loose_radius, options_.tight_radius);
            } else {
                geometry::NavmeshCacheResult n = geometry::cached_scene_navmeshes(
                    s->scene, options_.loose_radius, options_.tight_radius, options_.cache_dir / "navmesh");
                s->navmeshes = std::move(n.navmeshes);
                s->navmeshes_from_disk = n.loaded;
            }
            for (const auto& o : s->scene.objects) {
                if (o.interactable) {
                    s->found.emplace(o.id, geometry::find_affordances(o.mesh));
                }
            }
            if (options_.sdf_resolution > 0) {
                geometry::SdfOptions so;
                so.resolution = options_.sdf_resolution;
                so.threads = 1; // loads run beside synthesis; keep a core for it
                std::optional<geometry::SdfCache> cache;
                if (!options_.cache_dir.empty()) {
                    cache.emplace(options_.cache_dir / "sdf");
                }
                for (const auto& o : s->scene.objects) {
                    if (!o.interactable || o.mesh.empty()) {
                        continue;
                    }
                    if (cache) {
                        geometry::SdfCacheResult r = cache->get_or_build(o.mesh, so, o.id);
                        s->sdfs_from_disk += r.status == geometry::SdfCacheStatus::loaded ? 1 : 0;
                        s->sdfs.emplace(o.id, std::move(r.grid));
                    } else {
                        s->sdfs.emplace(o.id, geometry::build_sdf(o.mesh, so));
                    }
                }
            }
            if (s->navmeshes.loose.empty()) {
                throw std::runtime_error("the scene has no walkable floor for the loose navmesh");
            }
            s->load_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            promise.set_value(s);
        } catch (...) {
            promise.set_exception(std::current_exception());
            const std::lock_guard lock(mutex_);
            scenes_.erase(key);
        }
    } else {
        out.from_cache = true;
    }
    try {
        out.scene = pending.get();
    } catch (const std::exception& e) {
        out.error = msg::BAD_REQUEST;
        // Paths relative to the root: a client has no business knowing the server's file system.
        std::string why = e.what();
        for (const std::string& prefix : {root_.string() + "/", root_.string()}) {
            for (auto at = why.find(prefix); at != std::string::npos; at = why.find(prefix, at)) {
                why.replace(at, prefix.size(), "");
            }
        }
        out.message = fmt::format("scene '{}' cannot be loaded: {}", scene_id, why);
        out.from_cache = false;
    }
    return out;
}

std::vector<std::string> SceneRegistry::available() const
{
    // The heartbeat asks every second: scan the root at most every 10 s.
    const std::lock_guard lock(listing_mutex_);
    const auto now = std::chrono::steady_clock::now();
    if (listed_at_ && now - *listed_at_ < std::chrono::seconds(10)) {
        return listing_;
    }
    std::vector<std::string> ids;
    std::error_code ec;
    for (auto it = fs::recursive_directory_iterator(root_, ec);
         !ec && it != fs::recursive_directory_iterator() && ids.size() < msg::MAX_SCENES_LISTED;
         it.increment(ec)) {
        if (it->path().extension() != ".json") {
            continue;
        }
        // The name as it stands under the root (never where a link points), and only when it
        // resolves to a scene inside the root, as a request for it would.
        const std::string id = it->path().lexically_relative(root_).generic_string();
        if (std::holds_alternative<fs::path>(resolve(root_, id))) {
            ids.push_back(id);
        }
    }
    std::sort(ids.begin(), ids.end());
    listing_ = ids;
    listed_at_ = now;
    return ids;
}

std::size_t SceneRegistry::loaded() const
{
    const std::lock_guard lock(mutex_);
    return scenes_.size();
}

std::vector<std::string> SceneRegistry::loaded_ids() const
{
    const std::lock_guard lock(mutex_);
    std::vector<std::string> ids;
    for (const auto& [id, pending] : scenes_) {
        if (pending.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
            ids.push_back(id);
        }
    }
    return ids;
}

msg::SceneInfo scene_info(const LoadedScene& s, const std::string& request_id, bool from_cache)
{
    msg::SceneInfo info;
    info.api_version(msg::CURRENT_API);
    info.request_id(request_id);
    info.scene_id(s.id);
    info.ok(true);
    std::vector<msg::ObjectInfo> objects;
    for (const auto& o : s.scene.objects) {
        msg::ObjectInfo oi;
        oi.id(o.id);
        oi.category(std::string(geometry::to_string(o.category)));
        oi.interactable(o.interactable);
        oi.affordances(s.affordances(o));
        const geometry::AABB b = o.mesh.bounds();
        oi.bounds_min().x(b.min.x());
        oi.bounds_min().y(b.min.y());
        oi.bounds_min().z(b.min.z());
        oi.bounds_max().x(b.max.x());
        oi.bounds_max().y(b.max.y());
        oi.bounds_max().z(b.max.z());
        objects.push_back(std::move(oi));
    }
    info.objects(std::move(objects));
    auto stats = [](const geometry::Navmesh& n) {
        msg::NavmeshStats st;
        st.agent_radius(n.config().agent_radius);
        st.triangles(static_cast<std::uint32_t>(n.triangles().size()));
        st.components(static_cast<std::uint32_t>(n.num_components()));
        st.area(n.area());
        return st;
    };
    info.loose(stats(s.navmeshes.loose));
    info.tight(stats(s.navmeshes.tight));
    info.load_seconds(s.load_seconds);
    info.from_cache(from_cache);
    return info;
}

} // namespace inhabit::server
