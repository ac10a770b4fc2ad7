#include <inhabit/motion/goal_body.hpp>
#include <inhabit/motion/locomotion.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace inhabit::motion {

namespace {

struct Fit {
    double penetration = 0, gap = 0;
};

// Deepest penetration (object SDF and floor) over all vertices; smallest SDF over the contact ones.
Fit fit(const BodyModel& body, const Pose& p, const geometry::SdfGrid& sdf, geometry::Action action,
        bool ignore_lower_legs = false)
{
    const Eigen::Matrix3Xf v = body.vertices(body.joints(p)).cast<float>();
    Eigen::VectorXf d(v.cols());
    sdf.sample(v, d);
    Fit f;
    f.gap = std::numeric_limits<double>::max();
    for (Eigen::Index i = 0; i < v.cols(); ++i) {
        const int j = body.vertex_joint(static_cast<std::size_t>(i));
        const bool lower_leg = j == index(Joint::left_knee) || j == index(Joint::right_knee) ||
                               j == index(Joint::left_ankle) || j == index(Joint::right_ankle) ||
                               j == index(Joint::left_foot) || j == index(Joint::right_foot);
        if (!(ignore_lower_legs && lower_leg)) {
            f.penetration =
                std::max({f.penetration, static_cast<double>(-d[i]), static_cast<double>(-v(2, i))});
        }
        const bool contact = action == geometry::Action::lie || j == index(Joint::pelvis) ||
                             j == index(Joint::left_hip) || j == index(Joint::right_hip);
        if (contact) {
            f.gap = std::min(f.gap, static_cast<double>(d[i]));
        }
    }
    return f;
}

double yaw_of(const Eigen::Vector2d& facing)
{
    return std::atan2(-facing.x(), facing.y()); // 0 = facing +y
}

} // namespace

Pose seated_pose(const Skeleton& s, const Eigen::Vector3d& pelvis, const Eigen::Vector2d& facing, double knee)
{
    Pose p = standing_pose(s, pelvis.x(), pelvis.y(), yaw_of(facing));
    p.root = pelvis;
    const Eigen::Quaterniond hip(
        Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitX()));            // thighs forward
    const Eigen::Quaterniond bend(Eigen::AngleAxisd(-knee, Eigen::Vector3d::UnitX())); // shins down
    for (const Joint j : {Joint::left_hip, Joint::right_hip}) {
        p.local[static_cast<std::size_t>(index(j))] = hip;
    }
    for (const Joint j : {Joint::left_knee, Joint::right_knee}) {
        p.local[static_cast<std::size_t>(index(j))] = bend;
    }
    // Hands forward on the lap, clear of armrests (arms hanging by the sides would pass through them).
    const Eigen::Quaterniond down(Eigen::AngleAxisd(-std::numbers::pi / 4, Eigen::Vector3d::UnitX()));
    p.local[static_cast<std::size_t>(index(Joint::left_shoulder))] =
        down * Eigen::AngleAxisd(-std::numbers::pi / 2, Eigen::Vector3d::UnitZ());
    p.local[static_cast<std::size_t>(index(Joint::right_shoulder))] =
        down * Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ());
    return p;
}

Pose lying_pose(const Skeleton& s, const Eigen::Vector3d& pelvis, const Eigen::Vector2d& head)
{
    Pose p = standing_pose(s, 0, 0, 0);
    // Rest axes (right, forward, up) → world (forward × head, up, head): on the back, face up.
    const Eigen::Vector3d h(head.x(), head.y(), 0), chest = Eigen::Vector3d::UnitZ();
    Eigen::Matrix3d r;
    r.col(0) = chest.cross(h.normalized());
    r.col(1) = chest;
    r.col(2) = h.normalized();
    p.local[0] = Eigen::Quaterniond(r);
    p.root = pelvis;
    return p;
}

std::vector<GoalBody> goal_bodies(const BodyModel& body, const geometry::Affordances& a,
                                  const geometry::SdfGrid& sdf, geometry::Action action,
                                  const GoalBodyOptions& o)
{
    const Skeleton& s = body.skeleton();
    std::vector<GoalBody> out;
    const auto& places = action == geometry::Action::sit ? a.sit : a.lie;
    for (const geometry::Affordance& aff : places) {
        if (static_cast<int>(out.size()) >= o.max_goals) {
            break;
        }
        // While settling, the shins point forward (knees at 35°) so the feet cannot reach the floor
        // before the seat does; the knees are set for the floor afterwards.
        const auto make = [&](const Eigen::Vector3d& pelvis) {
            return action == geometry::Action::sit ? seated_pose(s, pelvis, aff.facing, 0.6)
                                                   : lying_pose(s, pelvis, aff.facing);
        };
        // Lower from well above the surface until the contact vertices touch it.
        // Seated: start over the middle of the seat (the buttocks reach ~10 cm behind the hip joints
        // and would catch the top of a backrest) and slide back after touching down.
        Eigen::Vector3d pelvis = aff.pelvis + Eigen::Vector3d(0, 0, 0.35);
        if (action == geometry::Action::sit && aff.backrest) {
            pelvis += 0.12 * Eigen::Vector3d(aff.facing.x(), aff.facing.y(), 0);
        }
        const bool legs_later = action == geometry::Action::sit; // the knees are set afterwards
        Fit f = fit(body, make(pelvis), sdf, action, legs_later);
        for (int k = 0; k < 160 && f.gap > o.contact; ++k) {
            const double step = std::clamp(f.gap * 0.8, 0.002, 0.02);
            const Fit next = fit(body, make(pelvis - Eigen::Vector3d(0, 0, step)), sdf, action, legs_later);
            if (next.penetration > std::max(f.penetration, o.contact)) {
                break; // something else would go in first (an armrest, the floor)
            }
            pelvis.z() -= step;
            f = next;
        }
        if (action == geometry::Action::sit && aff.backrest) {
            // Sit back toward the backrest while nothing goes in.
            const Eigen::Vector3d back(-aff.facing.x(), -aff.facing.y(), 0);
            for (int k = 0; k < 25; ++k) {
                const Fit next = fit(body, make(pelvis + 0.01 * back), sdf, action, legs_later);
                if (next.penetration > std::max(f.penetration, o.contact) || next.gap > 2 * o.contact) {
                    break;
                }
                pelvis += 0.01 * back;
                f = next;
            }
        }
        GoalBody g;
        g.action = action;
        g.pose = make(pelvis);
        if (action == geometry::Action::sit) {
            // Knees: the angle that puts the lowest foot point nearest the floor (feet dangle from
            // a bar stool), without the shins going into the object.
            // On a deep sofa the legs rest along the cushion; on a chair the feet reach the floor.
            double best = std::numbers::pi / 2, best_err = std::numeric_limits<double>::max();
            for (double knee = 0.1; knee <= 2.0; knee += 0.05) {
                const Pose q = seated_pose(s, pelvis, aff.facing, knee);
                const Eigen::Matrix3Xd v = body.vertices(body.joints(q));
                const double low = v.row(2).minCoeff();
                const Fit fq = fit(body, q, sdf, action);
                const double err = 0.2 * std::abs(low) + 10.0 * std::max(0.0, fq.penetration - f.penetration);
                if (err < best_err) {
                    best_err = err;
                    best = knee;
                }
            }
            g.pose = seated_pose(s, pelvis, aff.facing, best);
            f = fit(body, g.pose, sdf, action);
        }
        g.penetration = f.penetration;
        g.gap = f.gap;
        g.score = aff.score * std::clamp(1.0 - f.penetration / 0.03, 0.0, 1.0) *
                  std::clamp(1.0 - f.gap / 0.05, 0.0, 1.0);
        out.push_back(g);
    }
    std::stable_sort(out.begin(), out.end(),
                     [](const GoalBody& x, const GoalBody& y) { return x.score > y.score; });
    return out;
}

} // namespace inhabit::motion
