#pragma once
// Where a body can sit or lie on an object, from its geometry alone (no category, no learned
// model), so unseen chairs, stools, sofas, benches and beds work: a height field of the object
// seen from above; seats are flat, upward-facing regions at a sittable height big enough for a
// pelvis, lying places are long ones at bed or sofa height; the backrest (or headboard) side is
// where the object rises behind the region, and the body faces away from it.
#include <inhabit/geometry/mesh.hpp>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace inhabit::geometry {

enum class Action { sit, lie };
std::string_view to_string(Action a);

struct AffordanceOptions {
    double cell = 0.01;                    ///< [m] height-field resolution (thin backrests are ~3 cm)
    double sit_min = 0.30, sit_max = 0.65; ///< [m] seat heights
    double bar_max = 0.92,
           bar_side =
               0.6; ///< [m] higher seats up to bar_max, no wider than bar_side (bar stools, not tables)
    double lie_min = 0.20, lie_max = 0.68; ///< [m] lying surface heights (beds, sofas; not tables)
    double min_seat_side = 0.28;           ///< [m] a seat region is at least this in both directions
    double min_lie_length = 1.4, min_lie_width = 0.55; ///< [m] (the head may rest on a pillow beyond)
    double flat_normal = 0.8; ///< |n_z| above this is flat enough to sit or lie on (≤ 37°)
    double step = 0.03;       ///< [m] cells within this height join one region
    double back_rise = 0.15;  ///< [m] a backrest stands at least this above the seat
    double spacing = 0.6;     ///< [m] between seats along a long region (a sofa)
};

struct Affordance {
    Action action = Action::sit;
    Eigen::Vector3d pelvis = Eigen::Vector3d::Zero();  ///< where the pelvis goes, on the surface [m]
    Eigen::Vector2d facing = Eigen::Vector2d::UnitY(); ///< sit: the way the body faces; lie: feet → head
    double surface_height = 0.0;                       ///< [m]
    double length = 0.0, width = 0.0;                  ///< [m] of the supporting region (long × short side)
    bool backrest = false;                             ///< sit: there is one behind; lie: a headboard
    double score = 0.0;                                ///< plausibility, 0 … 1 (best first)
};

struct Affordances {
    std::vector<Affordance> sit, lie;   ///< best first
    std::string sit_reason, lie_reason; ///< when empty: why not, for a user
    bool can(Action a) const { return a == Action::sit ? !sit.empty() : !lie.empty(); }
};

/// Affordances of one object (world coordinates, z up, floor at z = 0).
Affordances find_affordances(const TriangleMesh& object, const AffordanceOptions& options = {});

} // namespace inhabit::geometry
