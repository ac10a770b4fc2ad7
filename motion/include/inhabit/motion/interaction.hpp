#pragma once
// The interaction policies' state and rewards (reference §2.1, §3.3): a body approaching a goal
// body (sit, lie) or standing up from one, with the object's SDF plus the floor slab telling it
// where the surfaces are. The policies, their training and the tree search build on these.
#include <inhabit/geometry/sdf.hpp>
#include <inhabit/motion/body.hpp>
#include <inhabit/motion/locomotion.hpp>

#include <Eigen/Core>

#include <span>

namespace inhabit::motion {

/// Per seed frame: markers (201) ‖ marker → goal-marker distance, clipped to 0.5 (67) ‖ unit
/// direction to the goal marker (201) ‖ SDF at the marker, clipped to [−0.5, 0.5] (67) ‖ unit SDF
/// gradient (201; 0 where the SDF was clipped at +0.5).
inline constexpr int kInteractionFeatures = kNumMarkers * 11; // 737

/// The object's SDF with the floor as a slab below z = 0 (so feet through the floor count as
/// penetration), in world coordinates.
class SceneSdf {
public:
    explicit SceneSdf(const geometry::SdfGrid* object) : object_(object) {}
    /// Values and unit gradients at world points.
    void sample(const Eigen::Ref<const Eigen::Matrix3Xf>& points, Eigen::Ref<Eigen::VectorXf> values,
                Eigen::Ref<Eigen::Matrix3Xf> gradients) const;
    /// Σ min(SDF, 0) over the points (≤ 0) [m].
    double negative_sum(const Eigen::Ref<const Eigen::Matrix3Xf>& points) const;

private:
    const geometry::SdfGrid* object_;
};

/// One seed frame's state. Everything in the seed's canonical frame: `markers` and `goal` 201
/// values each, `sdf` 67 values, `gradient` 201 values (world gradients rotated into the frame).
void interaction_state(std::span<const float> markers, std::span<const float> goal,
                       std::span<const float> sdf, std::span<const float> gradient, std::span<float> out);

struct InteractionRewardWeights {
    double contact_feet = 2, target = 1, penetration = 1;
    double foot_height = 0.02; ///< [m] the lowest foot marker's height standing
    static InteractionRewardWeights sit() { return {2, 1, 1, 0.02}; }
    static InteractionRewardWeights lie() { return {0, 1, 0.2, 0.02}; }
};

struct InteractionRewards {
    double floor = 0, skate = 0, contact_feet = 0, target = 0, penetration = 0, total = 0;
    double distance = 0; ///< [m] min over frames of the mean marker–goal-marker distance
};

/// Reference §3.3 on one primitive: `p` in the canonical frame (markers T × 201, origin height for
/// the floor), `goal` the goal body's 67 markers in that frame, `negative_sdf_sum` Σ min(SDF, 0) over
/// the body's vertices and the primitive's frames (SceneSdf::negative_sum), `vertices` how many
/// vertices the body has: the sum is scaled to SMPL-X's 10,475 so the reference's constants apply.
InteractionRewards interaction_rewards(const PrimitiveGeometry& p, std::span<const float> goal,
                                       double negative_sdf_sum, std::size_t vertices,
                                       const InteractionRewardWeights& w);

} // namespace inhabit::motion
