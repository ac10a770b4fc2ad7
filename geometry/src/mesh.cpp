#include <inhabit/geometry/error.hpp>
#include <inhabit/geometry/mesh.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <unordered_map>
#include <unordered_set>

namespace inhabit::geometry {

AABB TriangleMesh::bounds() const
{
    AABB b;
    for (const auto& v : vertices) {
        b.extend(v);
    }
    return b;
}

void TriangleMesh::append(const TriangleMesh& other)
{
    const int offset = static_cast<int>(vertices.size());
    vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
    faces.reserve(faces.size() + other.faces.size());
    for (const auto& f : other.faces) {
        faces.emplace_back(f.array() + offset);
    }
}

void TriangleMesh::transform(const Eigen::Isometry3d& t)
{
    for (auto& v : vertices) {
        v = t * v;
    }
}

void TriangleMesh::scale(double s)
{
    for (auto& v : vertices) {
        v *= s;
    }
}

double TriangleMesh::surface_area() const
{
    double a = 0.0;
    for (const auto& f : faces) {
        a += 0.5 * (vertices[f[1]] - vertices[f[0]]).cross(vertices[f[2]] - vertices[f[0]]).norm();
    }
    return a;
}

void validate_mesh(const TriangleMesh& mesh, const std::string& what)
{
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
        if (!mesh.vertices[i].allFinite()) {
            throw GeometryError(fmt::format("{}: vertex {} is not finite ({}, {}, {})", what, i,
                                            mesh.vertices[i].x(), mesh.vertices[i].y(),
                                            mesh.vertices[i].z()));
        }
    }
    const int n = static_cast<int>(mesh.vertices.size());
    for (std::size_t i = 0; i < mesh.faces.size(); ++i) {
        const auto& f = mesh.faces[i];
        if ((f.array() < 0).any() || (f.array() >= n).any()) {
            throw GeometryError(
                fmt::format("{}: triangle {} indexes vertex ({}, {}, {}) but the mesh has {} vertices", what,
                            i, f[0], f[1], f[2], n));
        }
    }
}

MeshCleanReport clean_mesh(TriangleMesh& mesh, double area_epsilon)
{
    MeshCleanReport report;
    // Weld vertices at exactly the same position (files often repeat them per face), so repeated
    // triangles are found by index below.
    {
        struct PosHash {
            std::size_t operator()(const Eigen::Vector3d& v) const
            {
                std::size_t h = 0;
                for (int k = 0; k < 3; ++k) {
                    h = h * 1000003u ^ std::hash<double>()(v[k] == 0.0 ? 0.0 : v[k]); // -0 == +0
                }
                return h;
            }
        };
        std::unordered_map<Eigen::Vector3d, int, PosHash> index;
        index.reserve(mesh.vertices.size());
        std::vector<int> weld(mesh.vertices.size());
        for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
            weld[i] = index.try_emplace(mesh.vertices[i], static_cast<int>(i)).first->second;
        }
        for (auto& f : mesh.faces) {
            for (int k = 0; k < 3; ++k) {
                f[k] = weld[static_cast<std::size_t>(f[k])];
            }
        }
    }
    struct KeyHash {
        std::size_t operator()(const std::array<int, 3>& k) const
        {
            return std::hash<long long>()((static_cast<long long>(k[0]) * 73856093LL) ^
                                          (static_cast<long long>(k[1]) * 19349663LL) ^
                                          (static_cast<long long>(k[2]) * 83492791LL));
        }
    };
    std::unordered_set<std::array<int, 3>, KeyHash> seen;
    seen.reserve(mesh.faces.size());
    std::vector<Eigen::Vector3i> kept;
    kept.reserve(mesh.faces.size());
    for (const auto& f : mesh.faces) {
        const double area2 = (mesh.vertices[f[1]] - mesh.vertices[f[0]])
                                 .cross(mesh.vertices[f[2]] - mesh.vertices[f[0]])
                                 .norm();
        if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2] || !(0.5 * area2 > area_epsilon)) {
            ++report.degenerate_removed;
            continue;
        }
        std::array<int, 3> key{f[0], f[1], f[2]};
        std::sort(key.begin(), key.end());
        if (!seen.insert(key).second) {
            ++report.duplicates_removed;
            continue;
        }
        kept.push_back(f);
    }
    mesh.faces = std::move(kept);

    std::vector<int> remap(mesh.vertices.size(), -1);
    std::vector<Eigen::Vector3d> vertices;
    vertices.reserve(mesh.vertices.size());
    for (auto& f : mesh.faces) {
        for (int k = 0; k < 3; ++k) {
            int& r = remap[static_cast<std::size_t>(f[k])];
            if (r < 0) {
                r = static_cast<int>(vertices.size());
                vertices.push_back(mesh.vertices[static_cast<std::size_t>(f[k])]);
            }
            f[k] = r;
        }
    }
    report.unreferenced_vertices = mesh.vertices.size() - vertices.size();
    mesh.vertices = std::move(vertices);
    return report;
}

OrientReport orient_outward(TriangleMesh& mesh)
{
    OrientReport report;
    const std::size_t n = mesh.faces.size();
    report.part.assign(n, -1);
    const std::vector<Eigen::Vector3i> original = mesh.faces;
    // Directed edge (a, b) → faces using it; an undirected edge joins the faces of both directions.
    struct EdgeHash {
        std::size_t operator()(const std::pair<int, int>& e) const
        {
            return std::hash<long long>()((static_cast<long long>(e.first) << 32) ^ static_cast<unsigned>(e.second));
        }
    };
    std::unordered_map<std::pair<int, int>, std::vector<int>, EdgeHash> edge_faces;
    edge_faces.reserve(3 * n);
    auto key = [](int a, int b) { return a < b ? std::pair{a, b} : std::pair{b, a}; };
    for (std::size_t f = 0; f < n; ++f) {
        for (int k = 0; k < 3; ++k) {
            edge_faces[key(mesh.faces[f][k], mesh.faces[f][(k + 1) % 3])].push_back(static_cast<int>(f));
        }
    }
    // True if face f walks the edge (a, b) from a to b.
    auto walks = [&](int f, int a, int b) {
        const auto& t = mesh.faces[static_cast<std::size_t>(f)];
        for (int k = 0; k < 3; ++k) {
            if (t[k] == a && t[(k + 1) % 3] == b) {
                return true;
            }
        }
        return false;
    };
    std::vector<int> stack;
    for (std::size_t seed = 0; seed < n; ++seed) {
        if (report.part[seed] >= 0) {
            continue;
        }
        const int part = static_cast<int>(report.parts++);
        std::vector<int> members;
        report.part[seed] = part;
        stack.push_back(static_cast<int>(seed));
        while (!stack.empty()) {
            const int f = stack.back();
            stack.pop_back();
            members.push_back(f);
            const Eigen::Vector3i t = mesh.faces[static_cast<std::size_t>(f)];
            for (int k = 0; k < 3; ++k) {
                const int a = t[k];
                const int b = t[(k + 1) % 3];
                const auto& around = edge_faces[key(a, b)];
                for (const int g : around) {
                    if (report.part[static_cast<std::size_t>(g)] >= 0) {
                        continue;
                    }
                    report.part[static_cast<std::size_t>(g)] = part;
                    // Only a manifold edge says which way the neighbour should face; across a
                    // non-manifold one (three or more faces) the parts merely touch.
                    if (around.size() == 2 && walks(g, a, b)) {
                        auto& h = mesh.faces[static_cast<std::size_t>(g)];
                        std::swap(h[1], h[2]);
                    }
                    stack.push_back(g);
                }
            }
        }
        // Signed volume about the part's centroid: a closed part facing outwards has a positive one,
        // an open shell (a box without its lid) nearly so.
        Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
        for (const int f : members) {
            for (int k = 0; k < 3; ++k) {
                centroid += mesh.vertices[static_cast<std::size_t>(mesh.faces[static_cast<std::size_t>(f)][k])];
            }
        }
        centroid /= 3.0 * static_cast<double>(members.size());
        double volume = 0.0;
        for (const int f : members) {
            const auto& t = mesh.faces[static_cast<std::size_t>(f)];
            volume += (mesh.vertices[t[0]] - centroid)
                          .dot((mesh.vertices[t[1]] - centroid).cross(mesh.vertices[t[2]] - centroid));
        }
        if (volume < 0.0) {
            for (const int f : members) {
                auto& h = mesh.faces[static_cast<std::size_t>(f)];
                std::swap(h[1], h[2]);
            }
        }
    }
    for (std::size_t f = 0; f < n; ++f) {
        report.flipped += original[f] != mesh.faces[f] ? 1u : 0u;
    }
    return report;
}

TriangleMesh make_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi)
{
    TriangleMesh m;
    for (int i = 0; i < 8; ++i) {
        m.vertices.emplace_back((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(),
                                (i & 4) ? hi.z() : lo.z());
    }
    // Two triangles per face, counter-clockwise seen from outside.
    const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                             {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& q : quads) {
        m.faces.emplace_back(q[0], q[1], q[2]);
        m.faces.emplace_back(q[0], q[2], q[3]);
    }
    return m;
}

TriangleMesh make_cylinder(const Eigen::Vector3d& base, double radius, double height, int segments)
{
    TriangleMesh m;
    segments = std::max(segments, 3);
    for (int i = 0; i < segments; ++i) {
        const double a = 2.0 * std::numbers::pi * i / segments;
        const Eigen::Vector3d d(radius * std::cos(a), radius * std::sin(a), 0.0);
        m.vertices.push_back(base + d);
        m.vertices.push_back(base + d + Eigen::Vector3d(0, 0, height));
    }
    const int bottom = static_cast<int>(m.vertices.size());
    m.vertices.push_back(base);
    m.vertices.push_back(base + Eigen::Vector3d(0, 0, height));
    for (int i = 0; i < segments; ++i) {
        const int j = (i + 1) % segments;
        const int b0 = 2 * i, t0 = 2 * i + 1, b1 = 2 * j, t1 = 2 * j + 1;
        m.faces.emplace_back(b0, b1, t1);
        m.faces.emplace_back(b0, t1, t0);
        m.faces.emplace_back(bottom, b1, b0);
        m.faces.emplace_back(bottom + 1, t0, t1);
    }
    return m;
}

TriangleMesh make_sphere(const Eigen::Vector3d& centre, double radius, int rings, int segments)
{
    if (rings < 2 || segments < 3 || !(radius > 0.0)) {
        throw GeometryError(fmt::format("make_sphere: need rings >= 2, segments >= 3 and radius > 0 (got {}, {}, {})",
                                        rings, segments, radius));
    }
    TriangleMesh m;
    m.vertices.push_back(centre + Eigen::Vector3d(0, 0, radius));
    for (int r = 1; r < rings; ++r) {
        const double theta = std::numbers::pi * r / rings;
        for (int s = 0; s < segments; ++s) {
            const double phi = 2.0 * std::numbers::pi * s / segments;
            m.vertices.push_back(centre + radius * Eigen::Vector3d(std::sin(theta) * std::cos(phi),
                                                                    std::sin(theta) * std::sin(phi), std::cos(theta)));
        }
    }
    m.vertices.push_back(centre - Eigen::Vector3d(0, 0, radius));
    const int south = static_cast<int>(m.vertices.size()) - 1;
    auto at = [&](int r, int s) { return 1 + (r - 1) * segments + (s % segments); };
    for (int s = 0; s < segments; ++s) {
        m.faces.emplace_back(0, at(1, s), at(1, s + 1));
        for (int r = 1; r + 1 < rings; ++r) {
            m.faces.emplace_back(at(r, s), at(r + 1, s), at(r + 1, s + 1));
            m.faces.emplace_back(at(r, s), at(r + 1, s + 1), at(r, s + 1));
        }
        m.faces.emplace_back(south, at(rings - 1, s + 1), at(rings - 1, s));
    }
    return m;
}

} // namespace inhabit::geometry
