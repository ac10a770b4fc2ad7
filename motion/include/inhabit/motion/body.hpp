#pragma once
// The open body model: the canonical skeleton, a closed surface of tapered elliptical capsules
// (one per segment, a few thousand vertices) posed by linear blend skinning, and the 67 SSM2
// markers. It plays every role SMPL-X plays in the method: markers for the primitives and
// policies, joints for the canonical frame and the contact metric, vertices for penetration.
#include <inhabit/geometry/mesh.hpp>
#include <inhabit/motion/skeleton.hpp>

#include <Eigen/Core>

#include <array>
#include <string_view>
#include <vector>

namespace inhabit::motion {

inline constexpr int kNumMarkers = 67;
/// SSM2 names in the reference's order (C7, CLAV, LANK, … RBHD).
std::string_view marker_name(int marker);
/// Index of a marker by name, or −1.
int marker_index(std::string_view name);
/// RHEE, RTOE, RRSTBEEF, LHEE, LTOE, LRSTBEEF: the foot markers the contact rewards use.
const std::array<int, 6>& foot_markers();

using Markers = Eigen::Matrix<double, 3, kNumMarkers>;

class BodyModel {
public:
    explicit BodyModel(const BodyShape& shape = {});

    const Skeleton& skeleton() const { return skeleton_; }
    /// The surface at rest (every segment a closed part; the parts overlap at the joints).
    const geometry::TriangleMesh& rest_mesh() const { return rest_mesh_; }
    std::size_t num_vertices() const { return rest_mesh_.vertices.size(); }

    JointTransforms joints(const Pose& pose) const { return forward_kinematics(skeleton_, pose); }
    /// Skinned vertices (3 × num_vertices) of a posed skeleton.
    Eigen::Matrix3Xd vertices(const JointTransforms& j) const;
    geometry::TriangleMesh posed_mesh(const JointTransforms& j) const;
    /// Markers move rigidly with their segment's joint; at rest each sits on a surface vertex.
    Markers markers(const JointTransforms& j) const;

    int marker_joint(int marker) const { return marker_joint_[static_cast<std::size_t>(marker)]; }
    int marker_vertex(int marker) const { return marker_vertex_[static_cast<std::size_t>(marker)]; }
    /// Where the marker sits relative to its joint, in the rest pose's axes.
    const Eigen::Vector3d& marker_offset(int marker) const
    {
        return marker_offset_[static_cast<std::size_t>(marker)];
    }
    /// The joint whose rotation moves most of each vertex.
    int vertex_joint(std::size_t v) const { return skin_[v].joint[0]; }
    /// A vertex's skinning: two joints and the first one's weight (the second gets the rest).
    struct VertexSkin {
        std::array<int, 2> joint;
        double weight;
    };
    VertexSkin skin(std::size_t v) const { return {skin_[v].joint, skin_[v].weight}; }

private:
    struct Skin {
        std::array<int, 2> joint{0, 0};
        double weight = 1.0; // of joint[0]; joint[1] gets the rest
    };
    Skeleton skeleton_;
    geometry::TriangleMesh rest_mesh_;
    std::vector<Skin> skin_;
    std::array<int, kNumMarkers> marker_joint_{};
    std::array<int, kNumMarkers> marker_vertex_{};
    std::array<Eigen::Vector3d, kNumMarkers> marker_offset_; // from its joint, rest axes
};

} // namespace inhabit::motion
