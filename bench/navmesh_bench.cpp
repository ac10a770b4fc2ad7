// Navmesh benchmark: our exact CGAL navmesh against Recast/Detour (a bench-only peer) on the same
// scenes, in one run, as ratios. Prints a markdown table (docs/benchmarks.md shows one).
//   build/release/bin/inhabit-bench-navmesh [--runs N] [--pairs N] [--shared DIR]
// Columns: build time of both navmeshes (loose 0.2 m + tight 0.05 m) for us and for Recast at cell
// size 0.05 (DIMOS's setting) and 0.02; path query time over the same start/goal pairs (ours:
// A* + funnel; Detour: findNearestPoly x2 + findPath + findStraightPath); one 16x16 walkability
// map; and walkable-area IoU of each against an exact ground truth sampled on a 2 cm grid.
#include <inhabit/geometry/navmesh.hpp>
#include <inhabit/geometry/path.hpp>
#include <inhabit/geometry/procedural.hpp>
#include <inhabit/geometry/scene_io.hpp>
#include <inhabit/geometry/walkability.hpp>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <DetourNavMesh.h>
#include <DetourNavMeshBuilder.h>
#include <DetourNavMeshQuery.h>
#include <Recast.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <random>
#include <vector>

namespace ig = inhabit::geometry;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

volatile std::size_t g_sink = 0; // keeps the timed loops' results alive

double ms(Clock::time_point a, Clock::time_point b)
{
    return std::chrono::duration<double, std::milli>(b - a).count();
}

double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
}

// ---------------------------------------------------------------------------------------------
// Recast/Detour, set up as DIMOS does (reference §5.2): y-up input, verts per poly 3, cell height
// 0.05, climb 0.1, slope 15°, agent height 2.0, library defaults for the rest.
struct RcDeleter {
    void operator()(rcHeightfield* p) const { rcFreeHeightField(p); }
    void operator()(rcCompactHeightfield* p) const { rcFreeCompactHeightfield(p); }
    void operator()(rcContourSet* p) const { rcFreeContourSet(p); }
    void operator()(rcPolyMesh* p) const { rcFreePolyMesh(p); }
    void operator()(rcPolyMeshDetail* p) const { rcFreePolyMeshDetail(p); }
    void operator()(dtNavMesh* p) const { dtFreeNavMesh(p); }
    void operator()(dtNavMeshQuery* p) const { dtFreeNavMeshQuery(p); }
};
template <class T> using RcPtr = std::unique_ptr<T, RcDeleter>;

struct RecastInput {
    std::vector<float> verts; // y-up
    std::vector<int> tris;
};

RecastInput recast_input(const ig::Scene& scene)
{
    RecastInput in;
    auto add = [&in](const Eigen::Vector3d& v) {
        in.verts.insert(in.verts.end(),
                        {static_cast<float>(v.x()), static_cast<float>(v.z()), static_cast<float>(-v.y())});
    };
    for (const auto& o : scene.objects) {
        const int base = static_cast<int>(in.verts.size() / 3);
        for (const auto& v : o.mesh.vertices) {
            add(v);
        }
        for (const auto& f : o.mesh.faces) {
            // (x, y, z) -> (x, z, -y) is a rotation: our upward CCW faces stay upward for Recast.
            in.tris.insert(in.tris.end(), {base + f[0], base + f[1], base + f[2]});
        }
    }
    for (const auto& poly : scene.floor) { // floor outlines as a fan (the benchmark's floors are convex)
        const int base = static_cast<int>(in.verts.size() / 3);
        for (const auto& p : poly) {
            add(Eigen::Vector3d(p.x(), p.y(), 0.0));
        }
        for (int k = 1; k + 1 < static_cast<int>(poly.size()); ++k) {
            in.tris.insert(in.tris.end(), {base, base + k, base + k + 1});
        }
    }
    return in;
}

struct DetourMesh {
    RcPtr<dtNavMesh> nav;
    RcPtr<dtNavMeshQuery> query;
};

DetourMesh recast_build(const RecastInput& in, double cs, double radius)
{
    rcContext ctx(false);
    rcConfig cfg{};
    cfg.cs = static_cast<float>(cs);
    cfg.ch = 0.05f;
    cfg.walkableSlopeAngle = 15.0f;
    cfg.walkableHeight = static_cast<int>(std::ceil(2.0 / cfg.ch));
    cfg.walkableClimb = static_cast<int>(std::floor(0.1 / cfg.ch));
    cfg.walkableRadius = static_cast<int>(std::ceil(radius / cs));
    cfg.maxEdgeLen = static_cast<int>(12.0 / cs);
    cfg.maxSimplificationError = 1.3f;
    cfg.minRegionArea = 8 * 8;
    cfg.mergeRegionArea = 20 * 20;
    cfg.maxVertsPerPoly = 3;
    cfg.detailSampleDist = static_cast<float>(6.0 * cs);
    cfg.detailSampleMaxError = 1.0f * cfg.ch;
    const int nv = static_cast<int>(in.verts.size() / 3), nt = static_cast<int>(in.tris.size() / 3);
    rcCalcBounds(in.verts.data(), nv, cfg.bmin, cfg.bmax);
    rcCalcGridSize(cfg.bmin, cfg.bmax, cfg.cs, &cfg.width, &cfg.height);

    RcPtr<rcHeightfield> hf(rcAllocHeightfield());
    rcCreateHeightfield(&ctx, *hf, cfg.width, cfg.height, cfg.bmin, cfg.bmax, cfg.cs, cfg.ch);
    std::vector<unsigned char> areas(static_cast<std::size_t>(nt), 0);
    rcMarkWalkableTriangles(&ctx, cfg.walkableSlopeAngle, in.verts.data(), nv, in.tris.data(), nt,
                            areas.data());
    rcRasterizeTriangles(&ctx, in.verts.data(), nv, in.tris.data(), areas.data(), nt, *hf, cfg.walkableClimb);
    rcFilterLowHangingWalkableObstacles(&ctx, cfg.walkableClimb, *hf);
    rcFilterLedgeSpans(&ctx, cfg.walkableHeight, cfg.walkableClimb, *hf);
    rcFilterWalkableLowHeightSpans(&ctx, cfg.walkableHeight, *hf);
    RcPtr<rcCompactHeightfield> chf(rcAllocCompactHeightfield());
    rcBuildCompactHeightfield(&ctx, cfg.walkableHeight, cfg.walkableClimb, *hf, *chf);
    rcErodeWalkableArea(&ctx, cfg.walkableRadius, *chf);
    rcBuildDistanceField(&ctx, *chf);
    rcBuildRegions(&ctx, *chf, 0, cfg.minRegionArea, cfg.mergeRegionArea);
    RcPtr<rcContourSet> cset(rcAllocContourSet());
    rcBuildContours(&ctx, *chf, cfg.maxSimplificationError, cfg.maxEdgeLen, *cset);
    RcPtr<rcPolyMesh> pmesh(rcAllocPolyMesh());
    rcBuildPolyMesh(&ctx, *cset, cfg.maxVertsPerPoly, *pmesh);
    RcPtr<rcPolyMeshDetail> dmesh(rcAllocPolyMeshDetail());
    rcBuildPolyMeshDetail(&ctx, *pmesh, *chf, cfg.detailSampleDist, cfg.detailSampleMaxError, *dmesh);

    for (int i = 0; i < pmesh->npolys; ++i) {
        pmesh->flags[i] = 1;
    }
    dtNavMeshCreateParams p{};
    p.verts = pmesh->verts;
    p.vertCount = pmesh->nverts;
    p.polys = pmesh->polys;
    p.polyAreas = pmesh->areas;
    p.polyFlags = pmesh->flags;
    p.polyCount = pmesh->npolys;
    p.nvp = pmesh->nvp;
    p.detailMeshes = dmesh->meshes;
    p.detailVerts = dmesh->verts;
    p.detailVertsCount = dmesh->nverts;
    p.detailTris = dmesh->tris;
    p.detailTriCount = dmesh->ntris;
    p.walkableHeight = 2.0f;
    p.walkableRadius = static_cast<float>(radius);
    p.walkableClimb = 0.1f;
    rcVcopy(p.bmin, pmesh->bmin);
    rcVcopy(p.bmax, pmesh->bmax);
    p.cs = cfg.cs;
    p.ch = cfg.ch;
    p.buildBvTree = true;
    unsigned char* data = nullptr;
    int size = 0;
    DetourMesh out;
    if (pmesh->npolys == 0 || !dtCreateNavMeshData(&p, &data, &size)) {
        return out;
    }
    out.nav.reset(dtAllocNavMesh());
    out.nav->init(data, size, DT_TILE_FREE_DATA); // the navmesh owns data from here
    out.query.reset(dtAllocNavMeshQuery());
    out.query->init(out.nav.get(), 4096);
    return out;
}

bool detour_walkable(const DetourMesh& m, const Eigen::Vector2d& p)
{
    const float c[3] = {static_cast<float>(p.x()), 0.0f, static_cast<float>(-p.y())};
    const float ext[3] = {0.001f, 0.3f, 0.001f};
    dtQueryFilter filter;
    dtPolyRef ref = 0;
    float nearest[3];
    bool over = false;
    m.query->findNearestPoly(c, ext, &filter, &ref, nearest, &over);
    return ref != 0 && over;
}

// ---------------------------------------------------------------------------------------------
// Exact ground truth, independent of both builders: a point is walkable iff it is on the floor,
// at least r from the floor's outline and at least r from every footprint of a triangle piece in
// the [step, agent height] band (distance to a convex polygon, computed exactly in doubles).
struct GroundTruth {
    std::vector<std::vector<Eigen::Vector2d>> pieces; // convex, or 2-point segments
    std::vector<ig::Polygon2> floor;

    static double seg_dist(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b)
    {
        const Eigen::Vector2d ab = b - a;
        const double t =
            ab.squaredNorm() > 0 ? std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
        return (a + t * ab - p).norm();
    }
    static bool inside(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p)
    {
        bool in = false;
        for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
            if ((poly[i].y() > p.y()) != (poly[j].y() > p.y()) &&
                p.x() < (poly[j].x() - poly[i].x()) * (p.y() - poly[i].y()) / (poly[j].y() - poly[i].y()) +
                            poly[i].x()) {
                in = !in;
            }
        }
        return in;
    }
    static double dist(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p)
    {
        if (poly.size() >= 3 && inside(poly, p)) {
            return 0.0;
        }
        double d = std::numeric_limits<double>::infinity();
        for (std::size_t i = 0; i < poly.size(); ++i) {
            d = std::min(d, seg_dist(p, poly[i], poly[(i + 1) % poly.size()]));
        }
        return d;
    }
    bool walkable(const Eigen::Vector2d& p, double r) const
    {
        bool on_floor = false;
        for (const auto& f : floor) {
            if (inside(f, p)) {
                on_floor = true;
                for (std::size_t i = 0; i < f.size(); ++i) {
                    if (seg_dist(p, f[i], f[(i + 1) % f.size()]) < r) {
                        return false;
                    }
                }
            }
        }
        if (!on_floor) {
            return false;
        }
        for (const auto& piece : pieces) {
            if (dist(piece, p) < r) {
                return false;
            }
        }
        return true;
    }
};

GroundTruth ground_truth(const ig::Scene& scene, double lo, double hi)
{
    GroundTruth gt;
    gt.floor = scene.floor;
    for (const auto& o : scene.objects) {
        for (const auto& f : o.mesh.faces) {
            std::vector<Eigen::Vector3d> poly{o.mesh.vertices[static_cast<std::size_t>(f[0])],
                                              o.mesh.vertices[static_cast<std::size_t>(f[1])],
                                              o.mesh.vertices[static_cast<std::size_t>(f[2])]};
            for (const auto& [plane, sign] : {std::pair{lo, 1.0}, std::pair{hi, -1.0}}) {
                std::vector<Eigen::Vector3d> out;
                for (std::size_t i = 0; i < poly.size(); ++i) {
                    const auto& a = poly[i];
                    const auto& b = poly[(i + 1) % poly.size()];
                    const double da = sign * (a.z() - plane), db = sign * (b.z() - plane);
                    if (da >= 0) {
                        out.push_back(a);
                    }
                    if ((da >= 0) != (db >= 0)) {
                        out.push_back(a + (b - a) * (da / (da - db)));
                    }
                }
                poly = std::move(out);
            }
            if (poly.empty()) {
                continue;
            }
            std::vector<Eigen::Vector2d> p2;
            for (const auto& v : poly) {
                p2.emplace_back(v.x(), v.y());
            }
            gt.pieces.push_back(std::move(p2));
        }
    }
    return gt;
}

// ---------------------------------------------------------------------------------------------

struct Case {
    std::string name;
    ig::Scene scene;
};

ig::Scene room(double side, std::uint64_t seed, int count_scale)
{
    ig::ProceduralRoomConfig cfg;
    cfg.min_extent = cfg.max_extent = side;
    cfg.walls = true;
    for (auto& [type, n] : cfg.max_counts) {
        n *= count_scale;
    }
    return ig::generate_room(seed, cfg);
}

} // namespace

int main(int argc, char** argv)
{
    CLI::App app{"Navmesh benchmark: Inhabit (CGAL, exact) vs Recast/Detour on the same scenes"};
    int runs = 5, pairs = 1000;
    std::string shared = INHABIT_SHARED_DIR;
    app.add_option("--runs", runs, "build repetitions (median)")->check(CLI::Range(1, 100));
    app.add_option("--pairs", pairs, "start/goal pairs for the path query")->check(CLI::Range(1, 100000));
    app.add_option("--shared", shared, "../shared folder, for rooms built from its furniture");
    CLI11_PARSE(app, argc, argv);

    std::vector<std::string> breakdown;
    std::vector<Case> cases{{"procedural 3x3 m", room(3.0, 3, 1)},
                            {"procedural 6x6 m", room(6.0, 6, 1)},
                            {"procedural 12x12 m", room(12.0, 12, 4)}};
    const fs::path assets = fs::path(shared) / "data/scenes/assets";
    if (fs::exists(assets / "INDEX.tsv")) {
        ig::ProceduralRoomConfig cfg;
        cfg.min_extent = cfg.max_extent = 6.0;
        cfg.walls = true;
        cfg.asset_folder = assets;
        cfg.asset_probability = 1.0;
        cases.push_back({"6x6 m, ../shared furniture", ig::generate_room(7, cfg)});
    } else {
        fmt::print("(../shared not found at {}: rooms of real furniture are left out)\n\n", shared);
    }

    fmt::print("| scene | tris | build ours (ms) | Recast cs 0.05 (ms) | ratio | Recast cs 0.02 (ms) | ratio "
               "| path ours (µs) "
               "| Detour (µs) | ratio | walk map (µs) | IoU ours | IoU Recast 0.05 | IoU Recast 0.02 |\n");
    fmt::print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (const auto& c : cases) {
        const ig::Scene& scene = c.scene;
        // Build times, median over runs; both radii.
        std::vector<double> ours, rc05, rc02;
        ig::SceneNavmeshes nav;
        const RecastInput rin = recast_input(scene);
        DetourMesh loose05, tight05, tight02;
        for (int r = 0; r < runs; ++r) {
            auto t0 = Clock::now();
            nav = ig::build_scene_navmeshes(scene, 0.2, 0.05);
            auto t1 = Clock::now();
            loose05 = recast_build(rin, 0.05, 0.2);
            tight05 = recast_build(rin, 0.05, 0.05);
            auto t2 = Clock::now();
            DetourMesh loose02 = recast_build(rin, 0.02, 0.2);
            tight02 = recast_build(rin, 0.02, 0.05);
            auto t3 = Clock::now();
            ours.push_back(ms(t0, t1));
            rc05.push_back(ms(t1, t2));
            rc02.push_back(ms(t2, t3));
        }

        // The same start/goal pairs for both, drawn on our loose navmesh.
        std::mt19937_64 rng(99);
        const ig::AABB b = scene.bounds();
        std::uniform_real_distribution<double> ux(b.min.x(), b.max.x()), uy(b.min.y(), b.max.y());
        std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> queries;
        while (static_cast<int>(queries.size()) < pairs) {
            const Eigen::Vector2d s(ux(rng), uy(rng)), g(ux(rng), uy(rng));
            if (nav.loose.is_walkable(s) && nav.loose.is_walkable(g)) {
                queries.emplace_back(s, g);
            }
        }
        ig::PathQuery pq(nav.loose);
        auto t0 = Clock::now();
        std::size_t sink = 0;
        for (const auto& [s, g] : queries) {
            sink += pq.find(s, g).waypoints.size();
        }
        const double ours_us = 1000.0 * ms(t0, Clock::now()) / static_cast<double>(queries.size());
        dtQueryFilter filter;
        constexpr int kMax = 2048;
        std::vector<dtPolyRef> polys(kMax), straight_refs(kMax);
        std::vector<float> straight(3 * kMax);
        std::vector<unsigned char> flags(kMax);
        const float ext[3] = {0.5f, 1.0f, 0.5f};
        t0 = Clock::now();
        for (const auto& [s, g] : queries) {
            const float sp[3] = {static_cast<float>(s.x()), 0.0f, static_cast<float>(-s.y())};
            const float gp[3] = {static_cast<float>(g.x()), 0.0f, static_cast<float>(-g.y())};
            dtPolyRef sref = 0, gref = 0;
            float sn[3], gn[3];
            loose05.query->findNearestPoly(sp, ext, &filter, &sref, sn);
            loose05.query->findNearestPoly(gp, ext, &filter, &gref, gn);
            int npolys = 0, nstraight = 0;
            loose05.query->findPath(sref, gref, sn, gn, &filter, polys.data(), &npolys, kMax);
            if (npolys > 0) {
                loose05.query->findStraightPath(sn, gn, polys.data(), npolys, straight.data(), flags.data(),
                                                straight_refs.data(), &nstraight, kMax);
            }
            sink += static_cast<std::size_t>(nstraight);
        }
        const double detour_us = 1000.0 * ms(t0, Clock::now()) / static_cast<double>(queries.size());

        // One walkability map, averaged over many bodies.
        std::vector<float> map(ig::kWalkMapCells);
        t0 = Clock::now();
        for (const auto& [s, g] : queries) {
            ig::walkability_map(nav.tight, {s, (g - s).normalized()}, map);
            sink += map[0] > 0 ? 1u : 0u;
        }
        const double map_us = 1000.0 * ms(t0, Clock::now()) / static_cast<double>(queries.size());

        // IoU on the tight radius against the exact ground truth, 2 cm grid.
        const GroundTruth gt = ground_truth(scene, 0.1, 2.0);
        std::size_t inter[3] = {0, 0, 0}, uni[3] = {0, 0, 0};
        for (double x = b.min.x() + 0.01; x < b.max.x(); x += 0.02) {
            for (double y = b.min.y() + 0.01; y < b.max.y(); y += 0.02) {
                const Eigen::Vector2d p(x, y);
                const bool truth = gt.walkable(p, 0.05);
                const bool got[3] = {nav.tight.is_walkable(p), tight05.query && detour_walkable(tight05, p),
                                     tight02.query && detour_walkable(tight02, p)};
                for (int k = 0; k < 3; ++k) {
                    inter[k] += (truth && got[k]) ? 1 : 0;
                    uni[k] += (truth || got[k]) ? 1 : 0;
                }
            }
        }
        auto iou = [&](int k) {
            return uni[k] ? static_cast<double>(inter[k]) / static_cast<double>(uni[k]) : 1.0;
        };
        const double mo = median(ours), m5 = median(rc05), m2 = median(rc02);
        fmt::print("| {} | {} | {:.1f} | {:.1f} | {:.2f}x | {:.1f} | {:.2f}x | {:.1f} | {:.1f} | {:.2f}x | "
                   "{:.1f} | {:.4f} | "
                   "{:.4f} | {:.4f} |\n",
                   c.name, scene.num_triangles(), mo, m5, mo / m5, m2, mo / m2, ours_us, detour_us,
                   ours_us / detour_us, map_us, iou(0), iou(1), iou(2));
        g_sink = sink;
        const auto& ls = nav.loose_stats;
        breakdown.push_back(fmt::format("| {} | {} | {} | {:.1f} | {:.1f} | {:.1f} | {:.1f} | {} |", c.name,
                                        ls.blocking_triangles, ls.obstacle_polygons, ls.ms_footprints,
                                        ls.ms_dilation, ls.ms_triangulation, ls.ms_index, ls.triangles));
    }
    fmt::print(
        "\nWhere our loose-navmesh build went (last run):\n\n| scene | blocking tris | obstacles | "
        "footprints ms | "
        "dilation ms | triangulation ms | index ms | nav triangles |\n|---|---|---|---|---|---|---|---|\n");
    for (const auto& line : breakdown) {
        fmt::print("{}\n", line);
    }
    fmt::print("\nratio = ours / peer (below 1.00x: ours is faster). Build = loose (r 0.2) + tight (r 0.05) "
               "navmesh; "
               "IoU on the tight one.\n");
    return 0;
}
