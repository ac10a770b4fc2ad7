#pragma once
// BVH motion files: a reader for real files (any hierarchy, per-joint channel orders, End Sites),
// a writer, forward kinematics, and export of any motion of the canonical body.
#include <inhabit/motion/skeleton.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace inhabit::motion {

enum class Channel { xpos, ypos, zpos, xrot, yrot, zrot };

struct BvhJoint {
    std::string name;
    int parent = -1;
    Eigen::Vector3d offset = Eigen::Vector3d::Zero();
    std::vector<Channel> channels;
    int first_channel = 0; // column of its first channel in a frame
    bool has_end_site = false;
    Eigen::Vector3d end_site = Eigen::Vector3d::Zero();
};

/// A clip as the file has it: file units, file axes, degrees.
struct BvhClip {
    std::vector<BvhJoint> joints; // parents before children
    double frame_time = 0.0;      // [s]
    Eigen::MatrixXd frames;       // frames × channels

    int num_channels() const { return static_cast<int>(frames.cols()); }
    int num_frames() const { return static_cast<int>(frames.rows()); }
    double fps() const { return 1.0 / frame_time; }
    /// Index of a joint by name, or −1.
    int find(std::string_view name) const;
    /// Local rotation of a joint in a frame, from its rotation channels in file order.
    Eigen::Matrix3d local_rotation(int joint, int frame) const;
    Eigen::Vector3d local_translation(int joint, int frame) const;
};

/// Parses BVH text; `what` names the source in errors. Throws MotionError on anything malformed:
/// truncated hierarchy or motion, a frame with the wrong number of values, NaN, zero frame time.
BvhClip parse_bvh(std::string_view text, std::string_view what = "BVH");
BvhClip read_bvh(const std::filesystem::path& file);
std::string format_bvh(const BvhClip& clip);
void write_bvh(const std::filesystem::path& file, const BvhClip& clip);

/// World transforms of every joint in one frame, file units and axes.
struct BvhPose {
    std::vector<Eigen::Vector3d> position;
    std::vector<Eigen::Matrix3d> rotation;
    std::vector<Eigen::Vector3d> end_site; // zero for joints without one
};
BvhPose bvh_forward_kinematics(const BvhClip& clip, int frame);

/// How a file's axes and units map to ours (z up, metres, facing +y).
struct BvhAxes {
    enum class Up { y, z } up = Up::y; // y-up files face +z at rest; z-up files face +y
    double unit = 0.01;                // file units → metres (cm: 0.01)
    /// Our coordinates of a file vector (before scaling): a proper rotation.
    Eigen::Matrix3d basis() const;
};

/// The canonical body's motion as a BVH clip (22 joints, End Sites at head, hands and toes), for
/// Blender, Unity or Unreal. Default: y-up, centimetres, the usual BVH convention.
BvhClip motion_to_bvh(const Skeleton& skeleton, const Motion& motion, const BvhAxes& axes = {});
/// The inverse, for a clip whose hierarchy is the canonical one (what motion_to_bvh writes).
Motion bvh_to_motion(const BvhClip& clip, const BvhAxes& axes = {});

} // namespace inhabit::motion
