// Signed distance fields: analytic shapes against closed forms, the meshes real furniture comes as
// (open, multi-part, flipped, duplicated), sampling, the disk cache and bad input.
#include <inhabit/geometry/assets.hpp>
#include <inhabit/geometry/error.hpp>
#include <inhabit/geometry/mesh.hpp>
#include <inhabit/geometry/scene_io.hpp>
#include <inhabit/geometry/sdf.hpp>
#include <inhabit/geometry/sdf_cache.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <unistd.h>

namespace ig = inhabit::geometry;
namespace fs = std::filesystem;
using Eigen::Vector3d;
using Eigen::Vector3f;

namespace {

double box_sdf(const Vector3d& p, const Vector3d& lo, const Vector3d& hi)
{
    const Vector3d c = 0.5 * (lo + hi);
    const Vector3d half = 0.5 * (hi - lo);
    const Vector3d q = (p - c).cwiseAbs() - half;
    return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

double capsule_sdf(const Vector3d& p, const Vector3d& a, const Vector3d& b, double r)
{
    const Vector3d ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    return (p - (a + t * ab)).norm() - r;
}

// A capsule along z: a UV sphere whose upper half is lifted by `length`.
ig::TriangleMesh make_capsule(double radius, double length)
{
    ig::TriangleMesh m = ig::make_sphere(Vector3d::Zero(), radius, 40, 64);
    for (auto& v : m.vertices) {
        if (v.z() > 1e-9) {
            v.z() += length;
        }
    }
    return m;
}

struct Comparison {
    double max_error_voxels = 0.0; // within the near band
    double wrong_sign_fraction = 0.0;
    std::size_t checked = 0;
};

// Grid samples against a closed form: error within `near` of the surface, signs everywhere except
// within `sign_slack` of the surface (where the mesh's chords and the closed form may disagree).
Comparison compare(const ig::SdfGrid& grid, const std::function<double(const Vector3d&)>& truth, double near,
                   double sign_slack)
{
    Comparison c;
    const auto& s = grid.spec();
    std::size_t wrong = 0, signs = 0;
    for (int k = 0; k < s.dims.z(); ++k) {
        for (int j = 0; j < s.dims.y(); ++j) {
            for (int i = 0; i < s.dims.x(); ++i) {
                const Vector3d p = s.point(i, j, k);
                const double t = truth(p);
                const double g = grid.values()[s.index(i, j, k)];
                if (std::abs(t) < near) {
                    c.max_error_voxels = std::max(c.max_error_voxels, std::abs(g - t) / s.spacing);
                    ++c.checked;
                }
                if (std::abs(t) > sign_slack) {
                    ++signs;
                    wrong += (t < 0) != (g < 0);
                }
            }
        }
    }
    c.wrong_sign_fraction = signs ? static_cast<double>(wrong) / static_cast<double>(signs) : 0.0;
    return c;
}

ig::SdfOptions small(int resolution = 48)
{
    ig::SdfOptions o;
    o.resolution = resolution;
    o.margin = 0.3;
    return o;
}

TEST(Sdf, SphereMatchesClosedFormWithinHalfAVoxel)
{
    const double r = 0.5;
    const ig::TriangleMesh mesh = ig::make_sphere(Vector3d(0.1, -0.2, 0.6), r, 64, 128);
    ig::SdfBuildStats stats;
    const ig::SdfGrid grid = ig::build_sdf(mesh, small(64), "sphere", &stats);
    // The mesh's chords sit up to r(1 - cos(π/64)) inside the true sphere.
    const double sag = r * (1 - std::cos(3.14159265 / 64));
    const auto truth = [&](const Vector3d& p) { return (p - Vector3d(0.1, -0.2, 0.6)).norm() - r; };
    const Comparison c = compare(grid, truth, 0.3, 2 * sag + 1e-6);
    EXPECT_GT(c.checked, 1000u);
    EXPECT_LE(c.max_error_voxels, 0.5 + sag / grid.spec().spacing);
    EXPECT_EQ(c.wrong_sign_fraction, 0.0);
    EXPECT_EQ(stats.parts, 1u);
    EXPECT_GT(stats.exact_voxels, 0u);
    EXPECT_LT(stats.exact_voxels, grid.spec().size() / 3) << "the narrow band should be narrow";
}

TEST(Sdf, BoxValuesAndGradientsMatchClosedForm)
{
    const Vector3d lo(-0.4, -0.25, 0.0), hi(0.4, 0.25, 0.45);
    const ig::SdfGrid grid = ig::build_sdf(ig::make_box(lo, hi), small(56), "box");
    const auto truth = [&](const Vector3d& p) { return box_sdf(p, lo, hi); };
    const Comparison c = compare(grid, truth, 0.3, 1e-9);
    EXPECT_LE(c.max_error_voxels, 0.5);
    EXPECT_EQ(c.wrong_sign_fraction, 0.0);

    // Gradients at random points off the medial surfaces point like the closed form's.
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-0.7, 0.7);
    int checked = 0;
    for (int n = 0; n < 4000 && checked < 500; ++n) {
        const Vector3d p(u(rng), u(rng), 0.22 + u(rng));
        const double h = 1e-5;
        Vector3d g;
        for (int a = 0; a < 3; ++a) {
            Vector3d e = Vector3d::Zero();
            e[a] = h;
            g[a] = (truth(p + e) - truth(p - e)) / (2 * h);
        }
        const Vector3d q = (p - 0.5 * (lo + hi)).cwiseAbs() - 0.5 * (hi - lo);
        if (std::abs(g.norm() - 1.0) > 1e-3 || (q.maxCoeff() < 0 && [&] {
                // inside: stay clear of the planes where two faces are equally near
                std::array<double, 3> v{q.x(), q.y(), q.z()};
                std::sort(v.begin(), v.end());
                return v[2] - v[1] < 0.05;
            }())) {
            continue;
        }
        if (q.maxCoeff() > 0 && q.maxCoeff() < 0.05) {
            continue; // too close to the surface for trilinear interpolation of a kink
        }
        Eigen::Matrix3Xf pts(3, 1);
        pts.col(0) = p.cast<float>();
        Eigen::VectorXf vals(1);
        Eigen::Matrix3Xf grads(3, 1);
        grid.sample(pts, vals, grads);
        EXPECT_GT(grads.col(0).cast<double>().dot(g.normalized()), 0.98) << p.transpose();
        ++checked;
    }
    EXPECT_GT(checked, 200);
}

TEST(Sdf, CapsuleMatchesClosedForm)
{
    const double r = 0.2, len = 0.6;
    const ig::SdfGrid grid = ig::build_sdf(make_capsule(r, len), small(64), "capsule");
    const auto truth = [&](const Vector3d& p) { return capsule_sdf(p, Vector3d::Zero(), Vector3d(0, 0, len), r); };
    const double sag = r * (1 - std::cos(3.14159265 / 40));
    const Comparison c = compare(grid, truth, 0.3, 2 * sag + 1e-6);
    EXPECT_LE(c.max_error_voxels, 0.5 + sag / grid.spec().spacing);
    EXPECT_EQ(c.wrong_sign_fraction, 0.0);
}

// A box without its lid (five faces, not watertight): inside is the container, as people expect
// of a drawer or a bathtub; distances near the walls are those of the closed box.
TEST(Sdf, OpenBoxWithoutLidIsInsideWhereTheContainerIs)
{
    const Vector3d lo(-0.3, -0.3, 0.0), hi(0.3, 0.3, 0.6);
    ig::TriangleMesh open = ig::make_box(lo, hi);
    std::erase_if(open.faces, [&](const Eigen::Vector3i& f) {
        return open.vertices[f[0]].z() > 0.59 && open.vertices[f[1]].z() > 0.59 && open.vertices[f[2]].z() > 0.59;
    });
    ASSERT_EQ(open.faces.size(), 10u);
    const ig::ExactSdf exact(open, "open box");
    EXPECT_TRUE(exact.inside(Vector3d(0, 0, 0.2)));   // deep in the container
    EXPECT_TRUE(exact.inside(Vector3d(0.2, 0.1, 0.1)));
    EXPECT_FALSE(exact.inside(Vector3d(0, 0, 0.9)));  // above the opening
    EXPECT_FALSE(exact.inside(Vector3d(0, 0, -0.1))); // below the bottom
    EXPECT_FALSE(exact.inside(Vector3d(0.5, 0, 0.3))); // beside a wall

    const ig::SdfGrid grid = ig::build_sdf(open, small(48), "open box");
    EXPECT_LT(grid.value(Vector3f(0, 0, 0.2)), -0.15f);
    EXPECT_LT(grid.value(Vector3f(0.2f, 0.1f, 0.1f)), 0.0f);
    EXPECT_GT(grid.value(Vector3f(0, 0, 0.85f)), 0.2f);
    EXPECT_NEAR(grid.value(Vector3f(0.45f, 0, 0.3f)), 0.15f, 0.5 * grid.spec().spacing);
    // The lower part of the container matches the closed box (the walls are nearer than the hole).
    const auto truth = [&](const Vector3d& p) { return box_sdf(p, lo, hi); };
    const auto& s = grid.spec();
    for (int k = 0; k < s.dims.z(); ++k) {
        for (int j = 0; j < s.dims.y(); ++j) {
            for (int i = 0; i < s.dims.x(); ++i) {
                const Vector3d p = s.point(i, j, k);
                if (p.z() < 0.3 && std::abs(truth(p)) > 1e-9) {
                    EXPECT_NEAR(grid.values()[s.index(i, j, k)], truth(p), 0.5 * s.spacing) << p.transpose();
                }
            }
        }
    }
}

// Two boxes overlapping, as separate parts: the union is itself a box, so its SDF is closed-form.
// The faces each box buries inside the other must not count as surface.
TEST(Sdf, OverlappingPartsGiveTheSdfOfTheirUnion)
{
    ig::TriangleMesh mesh = ig::make_box(Vector3d(0, 0, 0), Vector3d(0.6, 0.4, 0.4));
    mesh.append(ig::make_box(Vector3d(0.3, 0, 0), Vector3d(0.9, 0.4, 0.4)));
    ig::SdfBuildStats stats;
    const ig::SdfGrid grid = ig::build_sdf(mesh, small(56), "two boxes", &stats);
    EXPECT_EQ(stats.parts, 2u);
    EXPECT_LT(stats.surface_triangles, stats.triangles) << "the buried end faces should be dropped";
    const auto truth = [&](const Vector3d& p) { return box_sdf(p, Vector3d(0, 0, 0), Vector3d(0.9, 0.4, 0.4)); };
    const Comparison c = compare(grid, truth, 0.3, 1e-9);
    EXPECT_LE(c.max_error_voxels, 0.5);
    EXPECT_EQ(c.wrong_sign_fraction, 0.0);
    // The centre of the overlap sits on the union's medial ridge, where trilinear interpolation of
    // a kink loses up to about half a voxel.
    EXPECT_NEAR(grid.value(Vector3f(0.45f, 0.2f, 0.2f)), -0.2f, 0.6 * grid.spec().spacing);
}

// Flipped, mixed and duplicated faces give the same field as the clean box.
TEST(Sdf, FlippedAndDuplicatedFacesDoNotChangeTheField)
{
    const Vector3d lo(-0.3, -0.2, 0.0), hi(0.3, 0.2, 0.5);
    const ig::TriangleMesh clean = ig::make_box(lo, hi);
    ig::TriangleMesh flipped = clean;
    for (auto& f : flipped.faces) {
        std::swap(f[1], f[2]);
    }
    ig::TriangleMesh mixed = clean;
    for (std::size_t i = 0; i < mixed.faces.size(); i += 3) {
        std::swap(mixed.faces[i][1], mixed.faces[i][2]);
    }
    ig::TriangleMesh duplicated = clean;
    duplicated.append(flipped); // every face again, reversed, as a separate copy of the vertices
    const ig::SdfGrid reference = ig::build_sdf(clean, small(40), "clean");
    for (const auto* m : {&flipped, &mixed, &duplicated}) {
        const ig::SdfGrid g = ig::build_sdf(*m, small(40), "variant");
        ASSERT_EQ(g.values().size(), reference.values().size());
        for (std::size_t v = 0; v < g.values().size(); ++v) {
            ASSERT_NEAR(g.values()[v], reference.values()[v], 1e-5) << "voxel " << v;
        }
    }
}

TEST(Sdf, OrientOutwardFixesEachPart)
{
    ig::TriangleMesh m = ig::make_box(Vector3d(0, 0, 0), Vector3d(1, 1, 1));
    for (std::size_t i = 0; i < m.faces.size(); i += 2) {
        std::swap(m.faces[i][1], m.faces[i][2]);
    }
    ig::clean_mesh(m);
    const ig::OrientReport r = ig::orient_outward(m);
    EXPECT_EQ(r.parts, 1u);
    EXPECT_EQ(r.flipped, 6u);
    double volume = 0;
    for (const auto& f : m.faces) {
        volume += m.vertices[f[0]].dot(m.vertices[f[1]].cross(m.vertices[f[2]])) / 6.0;
    }
    EXPECT_NEAR(volume, 1.0, 1e-12);
}

TEST(Sdf, GridAgreesWithExactQueries)
{
    ig::TriangleMesh mesh = make_capsule(0.15, 0.5);
    mesh.append(ig::make_box(Vector3d(-0.4, -0.1, 0.2), Vector3d(0.4, 0.1, 0.3))); // a cross bar
    ig::SdfOptions o = small(64);
    const ig::SdfGrid grid = ig::build_sdf(mesh, o, "cross");
    const ig::ExactSdf exact(mesh, "cross");
    const auto& s = grid.spec();
    std::mt19937 rng(11);
    std::uniform_int_distribution<int> ui(0, s.dims.x() - 1), uj(0, s.dims.y() - 1), uk(0, s.dims.z() - 1);
    double worst = 0;
    int wrong = 0;
    for (int n = 0; n < 3000; ++n) {
        const int i = ui(rng), j = uj(rng), k = uk(rng);
        const double e = exact.signed_distance(s.point(i, j, k));
        const double g = grid.values()[s.index(i, j, k)];
        if (std::abs(e) < 0.3) {
            worst = std::max(worst, std::abs(e - g) / s.spacing);
        }
        wrong += (e < 0) != (g < 0);
    }
    EXPECT_LE(worst, 0.5);
    EXPECT_EQ(wrong, 0);
}

TEST(Sdf, BatchSamplingMatchesSinglePointsAndClampsOutside)
{
    const ig::SdfGrid grid = ig::build_sdf(ig::make_box(Vector3d(0, 0, 0), Vector3d(0.5, 0.5, 0.5)), small(32), "box");
    Eigen::Matrix3Xf pts(3, 5);
    pts.col(0) << 0.25f, 0.25f, 0.25f;
    pts.col(1) << 0.6f, 0.25f, 0.25f;
    pts.col(2) << 50.f, 0.25f, 0.25f;  // far outside: the border value, not a wild extrapolation
    pts.col(3) << 0.1f, 0.3f, 0.45f;
    pts.col(4) << std::nanf(""), 0.f, 0.f;
    Eigen::VectorXf vals(5);
    Eigen::Matrix3Xf grads(3, 5);
    grid.sample(pts, vals, grads);
    const float h = static_cast<float>(grid.spec().spacing);
    EXPECT_NEAR(vals[0], -0.25f, 0.6f * h); // the centre: a kink, interpolated
    EXPECT_NEAR(vals[1], 0.1f, 0.01f);
    const float border = static_cast<float>(grid.spec().max_corner().x());
    EXPECT_NEAR(vals[2], grid.value(Vector3f(border, 0.25f, 0.25f)), 1e-5f);
    EXPECT_GT(vals[2], 0.0f);
    EXPECT_TRUE(std::isnan(vals[4]));
    EXPECT_TRUE(grads.col(4).array().isNaN().all());
    for (int c = 0; c < 4; ++c) {
        EXPECT_FLOAT_EQ(vals[c], grid.value(pts.col(c)));
        EXPECT_NEAR(grads.col(c).norm(), 1.0f, 1e-5f);
    }
    EXPECT_GT(grads(0, 1), 0.99f); // +x face

    Eigen::VectorXf wrong_size(2);
    EXPECT_THROW(grid.sample(pts, wrong_size), ig::GeometryError);
}

TEST(Sdf, PenetrationSumsAndMaxDepth)
{
    const ig::SdfGrid grid = ig::build_sdf(ig::make_box(Vector3d(0, 0, 0), Vector3d(1, 1, 1)), small(48), "box");
    Eigen::Matrix3Xf pts(3, 4);
    pts.col(0) << 0.5f, 0.5f, 0.9f;  // 0.1 deep
    pts.col(1) << 0.5f, 0.5f, 0.7f;  // 0.3 deep
    pts.col(2) << 0.5f, 0.5f, 1.2f;  // outside
    pts.col(3) << -0.3f, 0.5f, 0.5f; // outside
    const ig::Penetration p = grid.penetration(pts);
    EXPECT_EQ(p.penetrating, 2u);
    EXPECT_NEAR(p.sum_abs_negative, 0.4, 0.01);
    EXPECT_NEAR(p.max_depth, 0.3, 0.01);
    pts(0, 3) = std::nanf("");
    EXPECT_THROW((void)grid.penetration(pts), ig::GeometryError);
}

TEST(Sdf, ReferenceLayoutIsTheDimosCubeWithAFloorSlab)
{
    const Vector3d lo(-0.3, -0.25, 0.0), hi(0.3, 0.25, 0.9);
    ig::SdfOptions o;
    o.layout = ig::SdfLayout::reference;
    o.resolution = 40;
    const ig::SdfGridSpec spec = ig::sdf_grid_spec(ig::AABB{lo, hi}, o);
    const double s = 0.5 * std::max({0.6 + 2, 0.5 + 2, 0.9 + 1});
    EXPECT_EQ(spec.dims, Eigen::Vector3i::Constant(40));
    EXPECT_NEAR(spec.spacing, 2 * s / 39, 1e-12);
    EXPECT_TRUE(spec.origin.isApprox(Vector3d(0, 0, 0.45) - Vector3d::Constant(s)));
    const ig::SdfGrid grid = ig::build_sdf(ig::make_box(lo, hi), o, "box");
    EXPECT_LT(grid.value(Vector3f(1.0f, 1.0f, -0.25f)), 0.0f); // in the slab, away from the box
    EXPECT_NEAR(grid.value(Vector3f(1.0f, 1.0f, 0.3f)), 0.3f, spec.spacing);
    EXPECT_NEAR(grid.value(Vector3f(0.0f, 0.0f, 0.6f)), -0.25f, spec.spacing);
}

TEST(Sdf, BadMeshesAndOptionsGiveClearErrors)
{
    const auto message = [](const std::function<void()>& f) -> std::string {
        try {
            f();
        } catch (const ig::GeometryError& e) {
            return e.what();
        }
        return "no error";
    };
    EXPECT_NE(message([] { (void)ig::build_sdf(ig::TriangleMesh{}, {}, "empty"); }).find("no triangles"),
              std::string::npos);
    ig::TriangleMesh nan = ig::make_box(Vector3d::Zero(), Vector3d::Ones());
    nan.vertices[3].x() = std::nan("");
    EXPECT_NE(message([&] { (void)ig::build_sdf(nan, {}, "nan"); }).find("nan"), std::string::npos);
    ig::TriangleMesh flat;
    flat.vertices = {Vector3d(0, 0, 0), Vector3d(1, 0, 0), Vector3d(2, 0, 0)};
    flat.faces = {Eigen::Vector3i(0, 1, 2)};
    EXPECT_NE(message([&] { (void)ig::build_sdf(flat, {}, "flat"); }).find("zero area"), std::string::npos);
    ig::SdfOptions bad;
    bad.resolution = 1;
    EXPECT_NE(message([&] { (void)ig::build_sdf(ig::make_box(Vector3d::Zero(), Vector3d::Ones()), bad, "box"); })
                  .find("resolution"),
              std::string::npos);
}

// Real third-party seats from ../shared: a probe just inside the seat under the middle of the
// object is inside, one above it outside. The seat is found by casting a vertical ray at the mesh
// (independent of the winding number under test).
TEST(SharedAssets, RealSeatsAreSolidAndFreeAbove)
{
    const fs::path root = fs::path(INHABIT_SHARED_DIR) / "data/scenes/assets";
    if (!fs::exists(root / "INDEX.tsv")) {
        GTEST_SKIP() << "../shared/data/scenes/assets not present: skipping the real-furniture SDF test";
    }
    const ig::AssetIndex index = ig::load_asset_index(root);
    int tested = 0;
    for (const auto c : {ig::Category::chair, ig::Category::armchair, ig::Category::sofa, ig::Category::stool}) {
        for (const ig::Asset* a : index.of(c)) {
            ig::MeshLoadOptions lo;
            lo.up = a->up;
            lo.scale = a->scale;
            lo.recentre = true;
            const ig::TriangleMesh mesh = ig::load_mesh_file(a->file, lo).mesh;
            const Vector3d centre = mesh.bounds().center();
            // Downward ray at the centre: heights where it crosses the surface, top first.
            std::vector<double> hits;
            for (const auto& f : mesh.faces) {
                const Vector3d &p0 = mesh.vertices[f[0]], &p1 = mesh.vertices[f[1]], &p2 = mesh.vertices[f[2]];
                const Eigen::Vector2d q = centre.head<2>();
                const auto edge = [&](const Vector3d& u, const Vector3d& v) {
                    return (v.x() - u.x()) * (q.y() - u.y()) - (v.y() - u.y()) * (q.x() - u.x());
                };
                const double e0 = edge(p0, p1), e1 = edge(p1, p2), e2 = edge(p2, p0);
                const double area = e0 + e1 + e2;
                if (std::abs(area) < 1e-12 || !((e0 >= 0 && e1 >= 0 && e2 >= 0) || (e0 <= 0 && e1 <= 0 && e2 <= 0))) {
                    continue;
                }
                hits.push_back((e1 * p0.z() + e2 * p1.z() + e0 * p2.z()) / area);
            }
            std::sort(hits.rbegin(), hits.rend());
            hits.erase(std::unique(hits.begin(), hits.end(), [](double x, double y) { return x - y < 0.005; }),
                       hits.end());
            if (hits.size() < 2 || hits[0] - hits[1] < 0.02) {
                continue; // no solid slab under the centre (a ring seat, a net): nothing to probe
            }
            const ig::ExactSdf exact(mesh, a->file.string());
            const Vector3d in(centre.x(), centre.y(), 0.5 * (hits[0] + hits[1]));
            const Vector3d above(centre.x(), centre.y(), hits[0] + 0.05);
            EXPECT_TRUE(exact.inside(in)) << a->file << " seat at z " << hits[0];
            EXPECT_FALSE(exact.inside(above)) << a->file;
            if (tested < 3) { // a few grids too (they take longer)
                const ig::SdfGrid grid = ig::build_sdf(mesh, small(64), a->file.string());
                EXPECT_LT(grid.value(in.cast<float>()), 0.0f) << a->file;
                EXPECT_NEAR(grid.value(above.cast<float>()), 0.05f, grid.spec().spacing) << a->file;
            }
            ++tested;
        }
    }
    EXPECT_GT(tested, 10);
}

// ---------------------------------------------------------------------------------------------
// Cache

class SdfCacheTest : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir_ = fs::temp_directory_path() /
               ("inhabit_sdf_cache_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    fs::path dir_;
    ig::TriangleMesh mesh_ = ig::make_box(Vector3d(0, 0, 0), Vector3d(0.4, 0.3, 0.5));
    ig::SdfOptions options_ = small(24);
};

TEST_F(SdfCacheTest, RoundTripLoadsTheSameGrid)
{
    ig::SdfCache cache(dir_);
    const ig::SdfCacheResult first = cache.get_or_build(mesh_, options_, "box");
    EXPECT_EQ(first.status, ig::SdfCacheStatus::built_missing);
    EXPECT_TRUE(fs::exists(first.file));
    const ig::SdfCacheResult second = cache.get_or_build(mesh_, options_, "box");
    EXPECT_EQ(second.status, ig::SdfCacheStatus::loaded);
    EXPECT_EQ(second.grid.values(), first.grid.values());
    EXPECT_EQ(second.grid.spec().dims, first.grid.spec().dims);
    EXPECT_EQ(second.grid.spec().origin, first.grid.spec().origin);
    for (std::size_t v = 0; v < first.grid.gradients().size(); ++v) {
        ASSERT_EQ(second.grid.gradients()[v], first.grid.gradients()[v]);
    }
    // Other options or another mesh: another key, another file.
    ig::SdfOptions other = options_;
    other.resolution = 20;
    EXPECT_NE(ig::sdf_cache_key(mesh_, other), ig::sdf_cache_key(mesh_, options_));
    ig::TriangleMesh moved = mesh_;
    moved.vertices[0].x() += 1e-6;
    EXPECT_NE(ig::sdf_cache_key(moved, options_), ig::sdf_cache_key(mesh_, options_));
}

TEST_F(SdfCacheTest, DamagedTruncatedAndStaleFilesAreRebuilt)
{
    ig::SdfCache cache(dir_);
    const ig::SdfCacheResult built = cache.get_or_build(mesh_, options_, "box");
    const auto size = fs::file_size(built.file);
    {
        std::fstream f(built.file, std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(static_cast<std::streamoff>(size / 2));
        const char junk = 0x5a;
        f.write(&junk, 1);
    }
    ig::SdfCacheResult r = cache.get_or_build(mesh_, options_, "box");
    EXPECT_EQ(r.status, ig::SdfCacheStatus::built_corrupt);
    EXPECT_NE(r.reason.find("checksum"), std::string::npos) << r.reason;
    EXPECT_EQ(r.grid.values(), built.grid.values());
    EXPECT_EQ(cache.get_or_build(mesh_, options_, "box").status, ig::SdfCacheStatus::loaded) << "rewritten";

    fs::resize_file(built.file, size - 100);
    r = cache.get_or_build(mesh_, options_, "box");
    EXPECT_EQ(r.status, ig::SdfCacheStatus::built_corrupt);
    EXPECT_NE(r.reason.find("truncated"), std::string::npos) << r.reason;

    // A file of another mesh under this key's name: stale, never used.
    const ig::SdfGrid other = ig::build_sdf(ig::make_box(Vector3d(0, 0, 0), Vector3d(1, 1, 1)), options_, "other");
    ig::write_sdf_file(built.file, other, 12345);
    r = cache.get_or_build(mesh_, options_, "box");
    EXPECT_EQ(r.status, ig::SdfCacheStatus::built_stale);
    EXPECT_EQ(r.grid.values(), built.grid.values());

    std::ofstream(built.file, std::ios::trunc) << "not an sdf";
    EXPECT_EQ(cache.get_or_build(mesh_, options_, "box").status, ig::SdfCacheStatus::built_corrupt);
    EXPECT_THROW((void)ig::read_sdf_file(dir_ / "missing.sdf", 1), ig::SdfFileError);
}

TEST_F(SdfCacheTest, UnwritableCacheStillReturnsTheGrid)
{
    fs::create_directories(dir_);
    ig::SdfCache cache(dir_);
    fs::permissions(dir_, fs::perms::owner_read | fs::perms::owner_exec);
    const ig::SdfCacheResult r = cache.get_or_build(mesh_, options_, "box");
    fs::permissions(dir_, fs::perms::owner_all);
    EXPECT_FALSE(r.grid.empty());
    if (::geteuid() != 0) { // root writes anyway
        EXPECT_NE(r.reason.find("cannot write"), std::string::npos) << r.reason;
    }
    // A cache folder that cannot exist (a file is in its place): built, not kept, said why.
    std::ofstream(dir_ / "blocker") << "x";
    ig::SdfCache blocked(dir_ / "blocker" / "sdf");
    EXPECT_FALSE(blocked.usable());
    const ig::SdfCacheResult b = blocked.get_or_build(mesh_, options_, "box");
    EXPECT_FALSE(b.grid.empty());
    EXPECT_NE(b.reason.find("cannot create"), std::string::npos) << b.reason;
}

} // namespace
