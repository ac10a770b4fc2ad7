#include <inhabit/geometry/assets.hpp>
#include <inhabit/geometry/procedural.hpp>

#include <fmt/format.h>

#include <cmath>
#include <map>
#include <numbers>

#include "rng.hpp"

namespace inhabit::geometry {

namespace {

using detail::Rng;

/// A placed footprint: centre, half extents, yaw. Overlap by the separating axis theorem.
struct OrientedRect {
    Eigen::Vector2d c;
    Eigen::Vector2d h;
    double yaw;
    std::array<Eigen::Vector2d, 2> axes() const
    {
        return {Eigen::Vector2d(std::cos(yaw), std::sin(yaw)),
                Eigen::Vector2d(-std::sin(yaw), std::cos(yaw))};
    }
};

bool overlaps(const OrientedRect& a, const OrientedRect& b, double gap)
{
    const auto aa = a.axes(), ba = b.axes();
    const Eigen::Vector2d d = b.c - a.c;
    for (const auto& axis : {aa[0], aa[1], ba[0], ba[1]}) {
        const double ra =
            (a.h.x() + gap / 2) * std::abs(aa[0].dot(axis)) + (a.h.y() + gap / 2) * std::abs(aa[1].dot(axis));
        const double rb =
            (b.h.x() + gap / 2) * std::abs(ba[0].dot(axis)) + (b.h.y() + gap / 2) * std::abs(ba[1].dot(axis));
        if (std::abs(d.dot(axis)) > ra + rb) {
            return false;
        }
    }
    return true;
}

SceneObject place(TriangleMesh mesh, Category category, std::string source, const std::string& id,
                  const Eigen::Vector2d& xy, double yaw)
{
    SceneObject o;
    o.id = id;
    o.category = category;
    o.interactable = default_interactable(o.category);
    o.transform =
        Eigen::Translation3d(xy.x(), xy.y(), 0.0) * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
    o.mesh = std::move(mesh);
    o.mesh.transform(o.transform);
    o.source = std::move(source);
    return o;
}

Polygon2 rect(double x0, double y0, double x1, double y1)
{
    return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

void add_walls(Scene& s, const Polygon2& floor, double height, std::uint64_t door_choice)
{
    constexpr double t = 0.1;
    // Wall centre line outside the floor outline, so the floor keeps its size.
    const double x0 = floor[0].x() - t / 2, y0 = floor[0].y() - t / 2, x1 = floor[2].x() + t / 2,
                 y1 = floor[2].y() + t / 2;
    const Polygon2 line = rect(x0, y0, x1, y1);
    const int seg = static_cast<int>(door_choice % 4);
    const double len =
        (line[static_cast<std::size_t>((seg + 1) % 4)] - line[static_cast<std::size_t>(seg)]).norm();
    SceneObject walls;
    walls.id = "walls";
    walls.category = Category::room;
    walls.mesh = make_walls(line, true, t, height, {{seg, len / 2, 0.9}});
    walls.source = "procedural:walls";
    s.objects.push_back(std::move(walls));
}

} // namespace

Scene generate_room(std::uint64_t seed, const ProceduralRoomConfig& cfg)
{
    Rng rng(seed);
    Scene s;
    s.name = fmt::format("procedural_{}", seed);
    const double ex = rng.uniform(cfg.min_extent, cfg.max_extent),
                 ey = rng.uniform(cfg.min_extent, cfg.max_extent);
    std::vector<OrientedRect> placed;
    // Real models, loaded once per file; their draws only happen when a folder is given, so rooms
    // without assets are the same for a seed whether or not assets exist elsewhere.
    const AssetIndex assets = cfg.asset_folder.empty() ? AssetIndex{} : load_asset_index(cfg.asset_folder);
    std::map<const Asset*, TriangleMesh> loaded;
    for (const auto& [type, max_count] : cfg.max_counts) {
        const int count = rng.integer(0, std::max(0, max_count));
        const std::vector<const Asset*> candidates = assets.of(category_of(type));
        for (int k = 0; k < count; ++k) {
            const std::uint64_t piece_seed = rng.next();
            TriangleMesh mesh;
            std::string source;
            if (!candidates.empty() && rng.uniform(0.0, 1.0) < cfg.asset_probability) {
                const Asset* a = candidates[static_cast<std::size_t>(
                    rng.integer(0, static_cast<int>(candidates.size()) - 1))];
                auto it = loaded.find(a);
                if (it == loaded.end()) {
                    MeshLoadOptions opt;
                    opt.up = a->up;
                    opt.scale = a->scale;
                    opt.recentre = true; // some kits carry a scene offset in their vertices
                    it = loaded.emplace(a, load_mesh_file(a->file, opt).mesh).first;
                }
                mesh = it->second;
                source = a->file.string();
            } else {
                mesh = make_furniture(type, piece_seed).mesh;
                source = fmt::format("procedural:{}?seed={}", to_string(type), piece_seed);
            }
            const Eigen::Vector3d size = mesh.bounds().size();
            for (int attempt = 0; attempt < cfg.attempts; ++attempt) {
                const OrientedRect r{{rng.uniform(-ex / 2, ex / 2), rng.uniform(-ey / 2, ey / 2)},
                                     {size.x() / 2, size.y() / 2},
                                     rng.uniform(0.0, 2.0 * std::numbers::pi)};
                bool free = true;
                for (const auto& p : placed) {
                    free = free && !overlaps(r, p, cfg.min_gap);
                }
                if (free) {
                    placed.push_back(r);
                    s.objects.push_back(place(std::move(mesh), category_of(type), std::move(source),
                                              fmt::format("{}_{}", to_string(type), k), r.c, r.yaw));
                    break;
                }
            }
        }
    }
    AABB b;
    b.extend(Eigen::Vector3d(-ex / 2, -ey / 2, 0.0));
    b.extend(Eigen::Vector3d(ex / 2, ey / 2, 0.0));
    for (const auto& o : s.objects) {
        b.extend(o.mesh.bounds());
    }
    const double m = cfg.floor_margin;
    s.floor.push_back(rect(b.min.x() - m, b.min.y() - m, b.max.x() + m, b.max.y() + m));
    if (cfg.walls) {
        add_walls(s, s.floor.front(), cfg.wall_height, rng.next());
    }
    return s;
}

} // namespace inhabit::geometry
