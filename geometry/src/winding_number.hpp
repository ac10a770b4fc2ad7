#pragma once
// Generalised winding number of a triangle soup (Jacobson et al. 2013), evaluated hierarchically
// with the first-order far-field expansion of Barill et al. 2018 ("Fast winding numbers").
#include <inhabit/geometry/mesh.hpp>

#include <Eigen/Core>

#include <vector>

namespace inhabit::geometry::detail {

class WindingNumber {
public:
    /// `accuracy` is β in Barill et al.: a node is expanded when the query is closer than β times its radius.
    explicit WindingNumber(const TriangleMesh& mesh, double accuracy = 2.0);
    double operator()(const Eigen::Vector3d& q) const;

private:
    struct Node {
        Eigen::Vector3d center;  // area-weighted centroid
        Eigen::Vector3d dipole;  // Σ area · normal of the triangles below
        double radius = 0.0;     // bounding sphere about center
        int first = 0, count = 0; // triangles [first, first + count) when a leaf
        int left = -1, right = -1;
    };
    int build(int first, int count);

    std::vector<Eigen::Vector3d> corners_; // 3 per triangle, in tree order
    std::vector<Node> nodes_;
    double beta_;
};

} // namespace inhabit::geometry::detail
