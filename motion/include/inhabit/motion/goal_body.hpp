#pragma once
// Goal bodies: the pose a body ends an interaction in (seated on a seat, lying on a bed or sofa),
// placed on an affordance of the object (geometry/affordance.hpp) and settled against the
// object's SDF: lowered until the seat (or the back, lying) touches the surface, slid back toward a
// backrest while nothing penetrates, the knees bent so the feet reach the floor. Ranked by the
// affordance's score and how cleanly the body fits.
//
// The poses come from motion capture when given (GoalPoses: the end poses of sit-down and
// lie-down clips, so goal bodies look like what the motion models can reach); otherwise they are
// built from the skeleton (hips and knees at right angles, supine, arms by the sides).
#include <inhabit/geometry/affordance.hpp>
#include <inhabit/geometry/sdf.hpp>
#include <inhabit/motion/body.hpp>

#include <filesystem>
#include <vector>

namespace inhabit::motion {

struct GoalBody {
    geometry::Action action = geometry::Action::sit;
    Pose pose;
    double penetration = 0; ///< [m] deepest body vertex inside the object or the floor
    double gap = 0;   ///< [m] from the contact vertices (seat: pelvis and thighs; lying: all) to the surface
    double score = 0; ///< 0 … 1, best first
};

/// End poses of sitting down (`sit`) and lying down (`lie`) from motion capture: joint rotations,
/// the root's rotation relative to its heading (sit: the way the body faces; lie: feet → head, both
/// turned to +y) and the root at the origin.
struct GoalPoses {
    std::vector<Pose> sit, lie;
    bool empty() const { return sit.empty() && lie.empty(); }
};
struct MocapDataset;
/// The seated and lying moments of the dataset's original (not augmented) sit and lie clips: each
/// clip's lowest pelvis, kept when it is a seat's height with the spine up (sit), or lying flat:
/// the pelvis below 0.2 m and the spine within 30° of the floor (lie).
GoalPoses extract_goal_poses(const MocapDataset& data, const BodyModel& body);
/// JSON (models/goal_poses.json). Throws MotionError naming the file when it is missing or damaged.
GoalPoses read_goal_poses(const std::filesystem::path& file);
void write_goal_poses(const std::filesystem::path& file, const GoalPoses& poses);

struct GoalBodyOptions {
    int max_goals = 6;
    double contact = 0.005;           ///< [m] settled when the contact vertices are this close to the surface
    const GoalPoses* poses = nullptr; ///< mocap templates; null or empty for the action: built poses
};

/// Goal bodies for `action` on an object with affordances `a` and SDF `sdf` (the object's own;
/// the floor is z = 0). Empty when the object offers no such affordance.
std::vector<GoalBody> goal_bodies(const BodyModel& body, const geometry::Affordances& a,
                                  const geometry::SdfGrid& sdf, geometry::Action action,
                                  const GoalBodyOptions& options = {});

/// The seated pose (hips and knees at right angles, arms down; or `pose`, a GoalPoses::sit entry,
/// with its knees set to `knee`) with the pelvis at `pelvis`, facing `facing` (xy).
Pose seated_pose(const Skeleton& s, const Eigen::Vector3d& pelvis, const Eigen::Vector2d& facing,
                 double knee = 1.5708, const Pose* pose = nullptr);
/// Lying on the back (or `pose`, a GoalPoses::lie entry), the head toward `head` (xy), the pelvis
/// at `pelvis`.
Pose lying_pose(const Skeleton& s, const Eigen::Vector3d& pelvis, const Eigen::Vector2d& head,
                const Pose* pose = nullptr);

} // namespace inhabit::motion
