// SDF benchmark: our narrow-band + sweep builder against (a) the naive build, one exact FCL query
// and winding number per voxel, and (b) exact brute force over all triangles, in one run, as
// ratios; error against exact distances; sampling throughput. Prints markdown tables
// (docs/benchmarks.md shows them).
//   build/release/bin/inhabit-bench-sdf [--resolution 128] [--probes 20000] [--shared DIR]
// The baselines are too slow to run over 2M voxels per mesh, so they are timed on the same random
// voxels the error is measured on and scaled to the whole grid (per-voxel cost × voxels); the
// table says so.
#include <inhabit/geometry/assets.hpp>
#include <inhabit/geometry/scene_io.hpp>
#include <inhabit/geometry/sdf.hpp>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>
#include <thread>
#include <vector>

namespace ig = inhabit::geometry;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using Eigen::Vector3d;

namespace {

volatile double g_sink = 0.0;

double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

struct Case {
    std::string name;
    ig::TriangleMesh mesh;
};

// Exact brute force: every triangle for the distance, every triangle's solid angle for the sign.
double brute_force_sdf(const ig::TriangleMesh& m, const Vector3d& p)
{
    double best = INFINITY;
    double w = 0.0;
    for (const auto& f : m.faces) {
        const Vector3d &a = m.vertices[f[0]], &b = m.vertices[f[1]], &c = m.vertices[f[2]];
        best = std::min(best, (ig::closest_point_on_triangle(p, a, b, c) - p).squaredNorm());
        const Vector3d x = a - p, y = b - p, z = c - p;
        const double lx = x.norm(), ly = y.norm(), lz = z.norm();
        w += 2.0 * std::atan2(x.dot(y.cross(z)), lx * ly * lz + x.dot(y) * lz + x.dot(z) * ly + y.dot(z) * lx);
    }
    w /= 4.0 * std::numbers::pi;
    return (w > 0.5 ? -1.0 : 1.0) * std::sqrt(best);
}

struct Row {
    std::string name;
    std::size_t triangles = 0;
    double ours_1t = 0, ours_nt = 0, naive = 0, brute = 0;
    std::size_t exact_voxels = 0, voxels = 0;
    double max_err_vox = 0, p99_err_vox = 0, sign_ok = 0;
};

Row run_case(const Case& c, int resolution, double band, int probes, int threads)
{
    Row row;
    row.name = c.name;
    ig::SdfOptions o;
    o.resolution = resolution;
    o.band = band;
    o.threads = 1;
    ig::SdfBuildStats stats;
    auto t0 = Clock::now();
    const ig::SdfGrid grid = ig::build_sdf(c.mesh, o, c.name, &stats);
    row.ours_1t = seconds(t0, Clock::now());
    o.threads = threads;
    t0 = Clock::now();
    const ig::SdfGrid grid_mt = ig::build_sdf(c.mesh, o, c.name);
    row.ours_nt = seconds(t0, Clock::now());
    g_sink = g_sink + grid_mt.values()[0];
    row.triangles = stats.triangles;
    row.exact_voxels = stats.exact_voxels;
    const auto& s = grid.spec();
    row.voxels = s.size();

    // Random voxels: exact values (= the naive builder's work, timed), our grid's error.
    const ig::ExactSdf exact(c.mesh, c.name);
    std::mt19937 rng(7);
    std::uniform_int_distribution<int> ui(0, s.dims.x() - 1), uj(0, s.dims.y() - 1), uk(0, s.dims.z() - 1);
    std::vector<Eigen::Vector3i> voxels(static_cast<std::size_t>(probes));
    for (auto& v : voxels) {
        v = {ui(rng), uj(rng), uk(rng)};
    }
    std::vector<double> truth(voxels.size());
    t0 = Clock::now();
    for (std::size_t i = 0; i < voxels.size(); ++i) {
        truth[i] = exact.signed_distance(s.point(voxels[i].x(), voxels[i].y(), voxels[i].z()));
    }
    row.naive = seconds(t0, Clock::now()) / static_cast<double>(voxels.size()) * static_cast<double>(s.size());
    std::vector<double> errors;
    std::size_t sign_ok = 0;
    for (std::size_t i = 0; i < voxels.size(); ++i) {
        const double g = grid.values()[s.index(voxels[i].x(), voxels[i].y(), voxels[i].z())];
        sign_ok += (g < 0) == (truth[i] < 0) || std::abs(truth[i]) < 1e-9;
        if (std::abs(truth[i]) < 0.3) {
            errors.push_back(std::abs(g - truth[i]) / s.spacing);
        }
    }
    std::sort(errors.begin(), errors.end());
    row.max_err_vox = errors.empty() ? 0 : errors.back();
    row.p99_err_vox = errors.empty() ? 0 : errors[errors.size() * 99 / 100];
    row.sign_ok = 100.0 * static_cast<double>(sign_ok) / static_cast<double>(voxels.size());

    // Brute force on a few of them (it is slow by design).
    const std::size_t nb = std::max<std::size_t>(20, std::min<std::size_t>(voxels.size(), 2'000'000 / row.triangles));
    t0 = Clock::now();
    double acc = 0;
    for (std::size_t i = 0; i < nb; ++i) {
        acc += brute_force_sdf(exact.surface(), s.point(voxels[i].x(), voxels[i].y(), voxels[i].z()));
    }
    row.brute = seconds(t0, Clock::now()) / static_cast<double>(nb) * static_cast<double>(s.size());
    g_sink = g_sink + acc;
    return row;
}

std::vector<Case> shared_cases(const fs::path& root)
{
    std::vector<Case> out;
    if (!fs::exists(root / "INDEX.tsv")) {
        return out;
    }
    const ig::AssetIndex index = ig::load_asset_index(root);
    const char* wanted[] = {"polyhaven/Rockingchair_01.glb", "polyhaven/BarberShopChair_01.glb",
                            "kaykit_furniture_bits/couch_pillows.glb", "kenney_furniture_kit/loungeSofaCorner.glb",
                            "kenney_furniture_kit/chairDesk.glb"};
    for (const char* w : wanted) {
        for (const auto& a : index.assets) {
            if (a.file == root / w) {
                ig::MeshLoadOptions lo;
                lo.up = a.up;
                lo.scale = a.scale;
                lo.recentre = true;
                out.push_back({w, ig::load_mesh_file(a.file, lo).mesh});
            }
        }
    }
    return out;
}

} // namespace

int main(int argc, char** argv)
{
    CLI::App app("SDF build and sampling benchmark");
    int resolution = 128;
    int probes = 20000;
    double band = ig::SdfOptions{}.band;
    int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    std::string shared = INHABIT_SHARED_DIR;
    app.add_option("--resolution", resolution, "grid samples along the longest axis")->check(CLI::Range(8, 512));
    app.add_option("--band", band, "exact band [voxels]")->check(CLI::Range(1.0, 64.0));
    app.add_option("--probes", probes, "random voxels for the error and the baselines")->check(CLI::Range(100, 1000000));
    app.add_option("--threads", threads, "threads for the multithreaded build")->check(CLI::Range(1, 256));
    app.add_option("--shared", shared, "the shared data folder (real furniture), if present");
    CLI11_PARSE(app, argc, argv);

    std::vector<Case> cases;
    cases.push_back({"sphere 1k", ig::make_sphere(Vector3d(0, 0, 0.5), 0.5, 17, 32)});
    cases.push_back({"sphere 10k", ig::make_sphere(Vector3d(0, 0, 0.5), 0.5, 51, 100)});
    cases.push_back({"sphere 50k", ig::make_sphere(Vector3d(0, 0, 0.5), 0.5, 157, 160)});
    for (auto& c : shared_cases(fs::path(shared) / "data/scenes/assets")) {
        cases.push_back(std::move(c));
    }

    fmt::print("SDF build, {}^3 grid (longest axis), margin 0.5 m, band {} voxels; {} threads for the MT column.\n"
               "Naive = one FCL query + winding number per voxel; brute = all triangles per voxel; both timed on\n"
               "{} random voxels and scaled to the grid. Error vs exact (FCL + winding number) on the same voxels,\n"
               "within 0.3 m of the surface; sign agreement on all of them.\n\n",
               resolution, band, threads, probes);
    fmt::print("| mesh | triangles | exact voxels | ours 1 thread [s] | ours {} threads [s] | naive [s] | brute [s] | "
               "naive / ours | brute / ours | max err [vox] | p99 err [vox] | sign ok [%] |\n",
               threads);
    fmt::print("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (const auto& c : cases) {
        const Row r = run_case(c, resolution, band, probes, threads);
        fmt::print("| {} | {} | {:.1f}% | {:.3f} | {:.3f} | {:.1f} | {:.0f} | {:.0f}x | {:.0f}x | {:.3f} | {:.3f} | {:.3f} |\n",
                   r.name, r.triangles, 100.0 * static_cast<double>(r.exact_voxels) / static_cast<double>(r.voxels),
                   r.ours_1t, r.ours_nt, r.naive, r.brute, r.naive / r.ours_1t, r.brute / r.ours_1t, r.max_err_vox,
                   r.p99_err_vox, r.sign_ok);
        std::fflush(stdout);
    }

    // Sampling throughput: the policy's batch (67 markers × 64 candidates) and the metrics' (5k body
    // vertices), against exact queries of the same points.
    const ig::TriangleMesh chair_like = ig::make_sphere(Vector3d(0, 0, 0.5), 0.5, 51, 100);
    const ig::SdfGrid grid = ig::build_sdf(chair_like, {});
    const ig::ExactSdf exact(chair_like);
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-0.9f, 0.9f);
    fmt::print("\nSampling (sphere 10k, 128^3), single thread:\n\n| batch | value [Mpts/s] | value+gradient [Mpts/s] | "
               "exact query [Mpts/s] | value / exact |\n|---|---|---|---|---|\n");
    for (const int batch : {67 * 64, 5000}) {
        Eigen::Matrix3Xf pts(3, batch);
        for (int c = 0; c < batch; ++c) {
            pts.col(c) = Eigen::Vector3f(u(rng), u(rng), 0.5f + u(rng));
        }
        Eigen::VectorXf vals(batch);
        Eigen::Matrix3Xf grads(3, batch);
        const int reps = 400;
        auto t0 = Clock::now();
        for (int r = 0; r < reps; ++r) {
            grid.sample(pts, vals);
            g_sink = g_sink + vals[r % batch];
        }
        const double v = batch * reps / seconds(t0, Clock::now()) / 1e6;
        t0 = Clock::now();
        for (int r = 0; r < reps; ++r) {
            grid.sample(pts, vals, grads);
            g_sink = g_sink + grads(0, r % batch);
        }
        const double vg = batch * reps / seconds(t0, Clock::now()) / 1e6;
        const int ne = std::min(batch, 2000);
        t0 = Clock::now();
        for (int c = 0; c < ne; ++c) {
            g_sink = g_sink + exact.signed_distance(pts.col(c).cast<double>());
        }
        const double e = ne / seconds(t0, Clock::now()) / 1e6;
        fmt::print("| {} | {:.1f} | {:.1f} | {:.3f} | {:.0f}x |\n", batch, v, vg, e, v / e);
    }
    return 0;
}
