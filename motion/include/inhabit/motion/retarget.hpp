#pragma once
// Retargeting BVH clips onto the canonical body: joint-name mapping tables (one per known CMU
// conversion), bone directions from the file's joint positions, twist from its joint rotations,
// root motion scaled by leg length, and feet put on the floor.
#include <inhabit/motion/body.hpp>
#include <inhabit/motion/bvh.hpp>

#include <array>
#include <string>
#include <vector>

namespace inhabit::motion {

/// Where a canonical joint is in the file: at joint `a`, or between `a` and `b` (a joint, or a's
/// End Site when `b` is empty and `end_site` is set) at fraction `t`. Its rotation comes from `a`.
struct JointSource {
    JointSource() = default;
    JointSource(std::string a_, std::string b_ = {}, double t_ = 0.0, bool end_site_ = false)
        : a(std::move(a_)), b(std::move(b_)), t(t_), end_site(end_site_)
    {
    }
    std::string a;
    std::string b;
    double t = 0.0;
    bool end_site = false;
};

struct RetargetMap {
    std::string name;
    std::array<JointSource, kNumJoints> joints;
    BvhAxes axes;
    bool first_frame_is_rest = false; // the converter prepended a reference pose: drop it
};

/// cgspeed "Daz-friendly, hip-corrected" release (../shared/data/mocap/cmu: 43 joints, root 'hip', cm).
const RetargetMap& daz_map();
/// cgspeed 3dsMax-friendly release (cmu_3dsmax: root 'Hips', 'LeftHip' > 'LeftKnee', CMU units).
const RetargetMap& max_map();
/// CMU-native 31-joint hierarchy of the MotionBuilder-friendly release (cmu_mb: 'LeftUpLeg' > 'LeftLeg').
const RetargetMap& mb_map();
/// The canonical body's own hierarchy, as motion_to_bvh writes it (y-up, cm): clips exported by
/// Inhabit, perhaps edited elsewhere, come back in.
const RetargetMap& inhabit_map();
/// The table whose joint names the clip has, or nullptr.
const RetargetMap* detect_map(const BvhClip& clip);

struct RetargetOptions {
    double max_root_speed = 12.0; // [m/s] faster root motion between frames is a capture glitch: rejected
    double floor_window = 1.0;    // [s] the lowest point of the body touches the floor once per window
};

struct RetargetResult {
    Motion motion;                 // at the file's frame rate
    double scale = 1.0;            // root translation: file units → canonical metres
    double mean_floor_shift = 0.0; // [m] mean vertical correction applied
};

/// Throws MotionError naming the clip when a mapped joint is missing or the root teleports.
RetargetResult retarget(const BvhClip& clip, const RetargetMap& map, const BodyModel& body,
                        const RetargetOptions& options = {}, std::string_view what = "clip");

/// Reference §8 foot contact: mean over frames 1..T−2 of exp(−max(min foot-joint speed − 0.075, 0))
/// · exp(−max(|min foot-joint height| − 0.05, 0)), over both ankles and feet, central differences.
double foot_contact_score(const Skeleton& skeleton, const Motion& motion);

} // namespace inhabit::motion
