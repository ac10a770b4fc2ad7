#pragma once
// Goal bodies: the pose a body ends an interaction in (seated on a seat, lying on a bed or sofa),
// placed on an affordance of the object (geometry/affordance.hpp) and settled against the
// object's SDF: lowered until the seat (or the back, lying) touches the surface, slid back toward a
// backrest while nothing penetrates, the knees bent so the feet reach the floor. Ranked by the
// affordance's score and how cleanly the body fits.
//
// Interim: the seated and lying poses are built from the skeleton (hips and knees at right angles,
// supine, arms by the sides), not yet taken from the end poses of mocap sit / lie clips.
#include <inhabit/geometry/affordance.hpp>
#include <inhabit/geometry/sdf.hpp>
#include <inhabit/motion/body.hpp>

#include <vector>

namespace inhabit::motion {

struct GoalBody {
    geometry::Action action = geometry::Action::sit;
    Pose pose;
    double penetration = 0; ///< [m] deepest body vertex inside the object or the floor
    double gap = 0;   ///< [m] from the contact vertices (seat: pelvis and thighs; lying: all) to the surface
    double score = 0; ///< 0 … 1, best first
};

struct GoalBodyOptions {
    int max_goals = 6;
    double contact = 0.005; ///< [m] settled when the contact vertices are this close to the surface
};

/// Goal bodies for `action` on an object with affordances `a` and SDF `sdf` (the object's own;
/// the floor is z = 0). Empty when the object offers no such affordance.
std::vector<GoalBody> goal_bodies(const BodyModel& body, const geometry::Affordances& a,
                                  const geometry::SdfGrid& sdf, geometry::Action action,
                                  const GoalBodyOptions& options = {});

/// The seated pose (hips and knees at right angles, arms down) with the pelvis at `pelvis`,
/// facing `facing` (xy).
Pose seated_pose(const Skeleton& s, const Eigen::Vector3d& pelvis, const Eigen::Vector2d& facing,
                 double knee = 1.5708);
/// Lying on the back, the head toward `head` (xy), the pelvis at `pelvis`.
Pose lying_pose(const Skeleton& s, const Eigen::Vector3d& pelvis, const Eigen::Vector2d& head);

} // namespace inhabit::motion
