#pragma once
// Foot locking: while a foot is planted (low and slow) its ankle is pinned where the contact began
// and the leg is bent to reach it by two-bone IK (hip and knee; the ankle keeps its world
// orientation); after the contact the ankle blends back to the synthesized motion. The learned
// primitives slide their feet a little; this removes the slide without touching the upper body.
#include <inhabit/motion/skeleton.hpp>

namespace inhabit::motion {

struct FootLockOptions {
    double height = 0.06; ///< [m] the foot joint this much above its standing height counts as low
    double speed = 1.0;   ///< [m/s] horizontal ankle speed below which a low foot is planted
    int blend_frames = 5; ///< frames to blend back after a contact ends
};

struct FootLockReport {
    int locked_frames[2] = {0, 0}; ///< left, right
    double max_correction = 0;     ///< [m] largest ankle move the IK made
};

/// Returns the motion with planted feet pinned. Root and upper body are unchanged.
Motion lock_feet(const Skeleton& skeleton, const Motion& motion, const FootLockOptions& options = {},
                 FootLockReport* report = nullptr);

} // namespace inhabit::motion
