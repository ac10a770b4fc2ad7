#pragma once
// The canonical skeleton: 22 body joints in SMPL-X's body order (so pelvis 0, left hip 1, right
// hip 2, as the reference's code indexes them), z up, metres. The rest pose is a T-pose facing +y
// with the body's right along +x; every local rotation is relative to that rest pose.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstddef>
#include <string_view>
#include <vector>

namespace inhabit::motion {

enum class Joint : int {
    pelvis,
    left_hip,
    right_hip,
    spine1,
    left_knee,
    right_knee,
    spine2,
    left_ankle,
    right_ankle,
    spine3,
    left_foot,
    right_foot,
    neck,
    left_collar,
    right_collar,
    head,
    left_shoulder,
    right_shoulder,
    left_elbow,
    right_elbow,
    left_wrist,
    right_wrist,
};
inline constexpr int kNumJoints = 22;
constexpr int index(Joint j)
{
    return static_cast<int>(j);
}

std::string_view joint_name(int joint);
/// Parent of each joint (−1 for the pelvis); parents come before children.
const std::array<int, kNumJoints>& joint_parents();
/// The joint's mirror image (left ↔ right; itself on the midline).
int mirror_joint(int joint);

/// Body proportions from two numbers. Any value in range gives a plausible adult.
struct BodyShape {
    double height = 1.75; // [m] standing, floor to crown; 1.40 … 2.10
    double build = 0.0;   // girth and hip width: −1 slim … 0 average … +1 heavy

    static BodyShape average() { return {}; }
    static BodyShape small() { return {1.55, -0.3}; }
    static BodyShape tall() { return {1.92, 0.0}; }
    static BodyShape heavy() { return {1.75, 1.0}; }
};
/// Throws MotionError if the shape is out of range or not finite.
void validate(const BodyShape& shape);

struct Skeleton {
    BodyShape shape;
    std::array<Eigen::Vector3d, kNumJoints> rest; // rest-pose joint positions, world [m], floor z = 0
    std::array<Eigen::Vector3d, kNumJoints>
        offset; // rest - rest of the parent (the pelvis: its rest position)

    static Skeleton from_shape(const BodyShape& shape);
    double bone_length(int joint) const { return offset[static_cast<std::size_t>(joint)].norm(); }
    /// Pelvis height above the floor at rest [m].
    double pelvis_height() const { return rest[0].z(); }
};

/// A pose: the pelvis position and every joint's rotation relative to its parent, from the rest pose.
struct Pose {
    Eigen::Vector3d root = Eigen::Vector3d::Zero();
    std::array<Eigen::Quaterniond, kNumJoints> local;
    Pose() { local.fill(Eigen::Quaterniond::Identity()); }
    /// The rest pose standing on the floor at (x, y).
    static Pose rest(const Skeleton& s, double x = 0.0, double y = 0.0);
};

/// World joint positions and rotations of a pose.
struct JointTransforms {
    std::array<Eigen::Vector3d, kNumJoints> position;
    std::array<Eigen::Matrix3d, kNumJoints> rotation; // global: rest-frame axes → world
};
JointTransforms forward_kinematics(const Skeleton& s, const Pose& pose);

/// A motion of the canonical body.
struct Motion {
    double fps = 40.0;
    std::vector<Pose> frames;
    double duration() const { return frames.empty() ? 0.0 : static_cast<double>(frames.size() - 1) / fps; }
};
/// The left-right mirror image (reflection through the x = 0 plane of the pose's frame, left and
/// right joints swapped); the skeleton is symmetric, so it is a valid pose of the same body.
Pose mirror(const Pose& p);
Motion mirror(const Motion& m);
/// Resamples to another frame rate (linear root, slerped rotations).
Motion resample(const Motion& m, double fps);

// ---------------------------------------------------------------------------------------------
// Rotations as features: the first two columns of the rotation matrix (Zhou et al. 2019), the
// continuous representation the networks use.

using Rot6 = Eigen::Matrix<double, 6, 1>;
Rot6 to_6d(const Eigen::Matrix3d& r);
/// Gram–Schmidt back to a rotation; any non-degenerate 6-vector gives one.
Eigen::Matrix3d from_6d(const Rot6& v);

/// Pose features: root position (3) then 22 local rotations in 6D (132): 135 numbers.
inline constexpr int kPoseFeatures = 3 + 6 * kNumJoints;
Eigen::Matrix<double, kPoseFeatures, 1> pose_to_features(const Pose& pose);
Pose pose_from_features(const Eigen::Ref<const Eigen::VectorXd>& features);

// ---------------------------------------------------------------------------------------------
// The canonical body frame (reference §0.1): origin at the pelvis, x from the left to the right
// hip in the floor plane, z up, y = z × x forward. Every primitive and policy state is expressed in
// the frame of its first frame.

struct BodyFrame {
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity(); // columns x, y, z (local → world)
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();

    static BodyFrame from_joints(const Eigen::Vector3d& pelvis, const Eigen::Vector3d& left_hip,
                                 const Eigen::Vector3d& right_hip);
    static BodyFrame from_joints(const JointTransforms& j);
    Eigen::Vector3d to_local(const Eigen::Vector3d& world) const
    {
        return rotation.transpose() * (world - origin);
    }
    Eigen::Vector3d to_world(const Eigen::Vector3d& local) const { return rotation * local + origin; }
    /// A pose re-expressed in this frame (its root rotation and position), and back.
    Pose to_local(const Pose& world) const;
    Pose to_world(const Pose& local) const;
    /// This frame followed by `inner` (a frame given in this frame's coordinates).
    BodyFrame compose(const BodyFrame& inner) const;
};

} // namespace inhabit::motion
