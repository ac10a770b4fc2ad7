#pragma once
// Internal: the foot-contact reward terms the locomotion and interaction rewards share
// (reference §3.1 r_floor and r_skate; §3.3 uses the skate term with xy speed only).
#include <inhabit/motion/locomotion.hpp>

namespace inhabit::motion::detail {

struct FootTerms {
    double floor = 0, skate = 0;
};
/// `p` needs ≥ 3 frames (the caller checks).
FootTerms foot_terms(const PrimitiveGeometry& p, double foot_height, bool xy_speed);

} // namespace inhabit::motion::detail
