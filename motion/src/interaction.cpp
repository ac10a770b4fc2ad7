#include <inhabit/motion/error.hpp>
#include <inhabit/motion/interaction.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "foot_terms.hpp"

namespace inhabit::motion {

namespace {

constexpr double kSmplxVertices = 10475.0;

} // namespace

void SceneSdf::sample(const Eigen::Ref<const Eigen::Matrix3Xf>& points, Eigen::Ref<Eigen::VectorXf> values,
                      Eigen::Ref<Eigen::Matrix3Xf> gradients) const
{
    if (object_ != nullptr) {
        object_->sample(points, values, gradients);
    } else {
        values.setConstant(std::numeric_limits<float>::max());
        gradients.setZero();
    }
    for (Eigen::Index i = 0; i < points.cols(); ++i) {
        if (points(2, i) < values[i]) { // the floor is nearer: its distance is the height
            values[i] = points(2, i);
            gradients.col(i) = Eigen::Vector3f::UnitZ();
        }
    }
}

double SceneSdf::negative_sum(const Eigen::Ref<const Eigen::Matrix3Xf>& points) const
{
    Eigen::VectorXf v(points.cols());
    Eigen::Matrix3Xf g(3, points.cols());
    sample(points, v, g);
    return static_cast<double>(v.cwiseMin(0.0f).sum());
}

void interaction_state(std::span<const float> markers, std::span<const float> goal,
                       std::span<const float> sdf, std::span<const float> gradient, std::span<float> out)
{
    constexpr auto n = static_cast<std::size_t>(kNumMarkers);
    if (markers.size() != 3 * n || goal.size() != 3 * n || sdf.size() != n || gradient.size() != 3 * n ||
        out.size() != static_cast<std::size_t>(kInteractionFeatures)) {
        throw MotionError(
            "interaction state: needs 67 markers, 67 goal markers, 67 SDF values and gradients");
    }
    float* o = out.data();
    std::copy(markers.begin(), markers.end(), o);
    float* dist = o + 3 * n;
    float* dir = dist + n;
    float* value = dir + 3 * n;
    float* grad = value + n;
    for (std::size_t m = 0; m < n; ++m) {
        const Eigen::Vector3f d = Eigen::Map<const Eigen::Vector3f>(goal.data() + 3 * m) -
                                  Eigen::Map<const Eigen::Vector3f>(markers.data() + 3 * m);
        const float len = d.norm();
        dist[m] = std::min(len, 0.5f);
        const Eigen::Vector3f u = len > 1e-9f ? Eigen::Vector3f(d / len) : Eigen::Vector3f::Zero();
        std::copy(u.data(), u.data() + 3, dir + 3 * m);
        value[m] = std::clamp(sdf[m], -0.5f, 0.5f);
        const Eigen::Vector3f g = Eigen::Map<const Eigen::Vector3f>(gradient.data() + 3 * m);
        const Eigen::Vector3f ug =
            sdf[m] >= 0.5f || g.norm() < 1e-12f ? Eigen::Vector3f::Zero() : Eigen::Vector3f(g.normalized());
        std::copy(ug.data(), ug.data() + 3, grad + 3 * m);
    }
}

InteractionRewards interaction_rewards(const PrimitiveGeometry& p, std::span<const float> goal,
                                       double negative_sdf_sum, std::size_t vertices,
                                       const InteractionRewardWeights& w)
{
    const Eigen::Index frames = p.markers.rows();
    if (frames < 3 || p.markers.cols() != 3 * kNumMarkers ||
        goal.size() != static_cast<std::size_t>(3 * kNumMarkers) || vertices == 0) {
        throw MotionError(
            "interaction rewards: a primitive needs ≥ 3 frames of 67 markers and a goal body's 67");
    }
    auto marker = [&](Eigen::Index t, int i) { return Eigen::Vector3f(p.markers.row(t).segment<3>(3 * i)); };
    InteractionRewards r;

    // Foot contact (reference §3.1's floor × skate, the speed in xy only: a foot lifted to sit is fine).
    const detail::FootTerms feet_terms = detail::foot_terms(p, w.foot_height, true);
    r.floor = feet_terms.floor;
    r.skate = feet_terms.skate;
    r.contact_feet = r.floor * r.skate;

    // Goal markers: the closest the primitive gets, as a mean over the 67 markers.
    double best = std::numeric_limits<double>::max();
    for (Eigen::Index t = 0; t < frames; ++t) {
        double sum = 0;
        for (int m = 0; m < kNumMarkers; ++m) {
            sum += (marker(t, m) - Eigen::Map<const Eigen::Vector3f>(goal.data() + 3 * m)).norm();
        }
        best = std::min(best, sum / kNumMarkers);
    }
    r.distance = best;
    r.target = 1.0 - std::sqrt(std::max(best, 1e-10));

    // Penetration: Σ min(SDF, 0) per frame (scaled to SMPL-X's vertex count) / 512, as the reference.
    const double per_frame = std::min(0.0, negative_sdf_sum) *
                             (kSmplxVertices / static_cast<double>(vertices)) / static_cast<double>(frames) /
                             512.0;
    r.penetration = std::exp(std::max(per_frame, -100.0));

    r.total = w.contact_feet * r.contact_feet + w.target * r.target + w.penetration * r.penetration;
    return r;
}

} // namespace inhabit::motion
