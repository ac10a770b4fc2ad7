#include "winding_number.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

namespace inhabit::geometry::detail {

namespace {
constexpr int leaf_size = 8;
constexpr double inv_4pi = 0.25 * std::numbers::inv_pi;

// Solid angle of triangle (a, b, c) seen from the origin over 4π (Van Oosterom & Strackee 1983).
double triangle_winding(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c)
{
    const double la = a.norm();
    const double lb = b.norm();
    const double lc = c.norm();
    const double det = a.dot(b.cross(c));
    const double div = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    return 2.0 * std::atan2(det, div) * inv_4pi;
}
} // namespace

WindingNumber::WindingNumber(const TriangleMesh& mesh, double accuracy) : beta_(accuracy)
{
    const int n = static_cast<int>(mesh.faces.size());
    corners_.reserve(3 * static_cast<std::size_t>(n));
    for (const auto& f : mesh.faces) {
        for (int k = 0; k < 3; ++k) {
            corners_.push_back(mesh.vertices[static_cast<std::size_t>(f[k])]);
        }
    }
    if (n > 0) {
        nodes_.reserve(static_cast<std::size_t>(2 * n / leaf_size + 2));
        build(0, n);
    }
}

int WindingNumber::build(int first, int count)
{
    const int id = static_cast<int>(nodes_.size());
    nodes_.emplace_back();
    auto tri = [&](int t, int k) -> const Eigen::Vector3d& { return corners_[3 * static_cast<std::size_t>(t) + k]; };

    Node node;
    node.first = first;
    node.count = count;
    double area = 0.0;
    Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY);
    Eigen::Vector3d hi = -lo;
    node.dipole.setZero();
    for (int t = first; t < first + count; ++t) {
        const Eigen::Vector3d n2 = (tri(t, 1) - tri(t, 0)).cross(tri(t, 2) - tri(t, 0));
        const double a = 0.5 * n2.norm();
        const Eigen::Vector3d c = (tri(t, 0) + tri(t, 1) + tri(t, 2)) / 3.0;
        node.dipole += 0.5 * n2;
        weighted += a * c;
        area += a;
        lo = lo.cwiseMin(c);
        hi = hi.cwiseMax(c);
    }
    node.center = area > 0.0 ? Eigen::Vector3d(weighted / area) : Eigen::Vector3d(0.5 * (lo + hi));
    for (int t = first; t < first + count; ++t) {
        for (int k = 0; k < 3; ++k) {
            node.radius = std::max(node.radius, (tri(t, k) - node.center).norm());
        }
    }
    if (count > leaf_size) {
        // Median split of the centroids along the longest axis.
        int axis = 0;
        (hi - lo).maxCoeff(&axis);
        std::vector<int> order(static_cast<std::size_t>(count));
        std::iota(order.begin(), order.end(), first);
        const int half = count / 2;
        auto centroid = [&](int t) { return tri(t, 0)[axis] + tri(t, 1)[axis] + tri(t, 2)[axis]; };
        std::nth_element(order.begin(), order.begin() + half, order.end(),
                         [&](int a, int b) { return centroid(a) < centroid(b); });
        std::vector<Eigen::Vector3d> sorted;
        sorted.reserve(3 * static_cast<std::size_t>(count));
        for (const int t : order) {
            for (int k = 0; k < 3; ++k) {
                sorted.push_back(tri(t, k));
            }
        }
        std::copy(sorted.begin(), sorted.end(), corners_.begin() + 3 * static_cast<std::ptrdiff_t>(first));
        node.left = build(first, half);
        node.right = build(first + half, count - half);
    }
    nodes_[static_cast<std::size_t>(id)] = node;
    return id;
}

double WindingNumber::operator()(const Eigen::Vector3d& q) const
{
    if (nodes_.empty()) {
        return 0.0;
    }
    double w = 0.0;
    int stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
        const Node& node = nodes_[static_cast<std::size_t>(stack[--top])];
        const Eigen::Vector3d r = node.center - q;
        const double d2 = r.squaredNorm();
        if (d2 > beta_ * beta_ * node.radius * node.radius) {
            // Far field: the node's triangles act as one dipole of moment Σ area·normal.
            w += inv_4pi * node.dipole.dot(r) / (d2 * std::sqrt(d2));
        } else if (node.left < 0) {
            for (int t = node.first; t < node.first + node.count; ++t) {
                const auto* c = &corners_[3 * static_cast<std::size_t>(t)];
                w += triangle_winding(c[0] - q, c[1] - q, c[2] - q);
            }
        } else {
            stack[top++] = node.left;
            stack[top++] = node.right;
        }
    }
    return w;
}

} // namespace inhabit::geometry::detail
