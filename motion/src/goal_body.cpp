#include <inhabit/geometry/atomic_file.hpp>
#include <inhabit/motion/dataset.hpp>
#include <inhabit/motion/error.hpp>
#include <inhabit/motion/goal_body.hpp>
#include <inhabit/motion/locomotion.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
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

namespace {

// A template (root at the origin, heading +y) turned to `yaw` and moved to `pelvis`.
Pose placed(const Pose& t, const Eigen::Vector3d& pelvis, double yaw)
{
    Pose p = t;
    p.local[0] = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())) * t.local[0];
    p.root = pelvis;
    return p;
}

// Knees drawn up: the hips flexed by half of `bend`, the knees by all of it.
Pose knees_up(Pose p, double bend)
{
    if (bend <= 0.0) {
        return p;
    }
    for (const Joint j : {Joint::left_hip, Joint::right_hip}) {
        auto& q = p.local[static_cast<std::size_t>(index(j))];
        q = q * Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * bend, Eigen::Vector3d::UnitX()));
    }
    for (const Joint j : {Joint::left_knee, Joint::right_knee}) {
        auto& q = p.local[static_cast<std::size_t>(index(j))];
        q = q * Eigen::Quaterniond(Eigen::AngleAxisd(-bend, Eigen::Vector3d::UnitX()));
    }
    return p;
}

} // namespace

Pose seated_pose(const Skeleton& s, const Eigen::Vector3d& pelvis, const Eigen::Vector2d& facing, double knee,
                 const Pose* pose)
{
    if (pose != nullptr) {
        Pose p = placed(*pose, pelvis, yaw_of(facing));
        for (const Joint j : {Joint::left_knee, Joint::right_knee}) {
            p.local[static_cast<std::size_t>(index(j))] = Eigen::AngleAxisd(-knee, Eigen::Vector3d::UnitX());
        }
        return p;
    }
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

Pose lying_pose(const Skeleton& s, const Eigen::Vector3d& pelvis, const Eigen::Vector2d& head,
                const Pose* pose)
{
    if (pose != nullptr) {
        return placed(*pose, pelvis, yaw_of(head));
    }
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
    std::vector<const Pose*> templates;
    if (o.poses != nullptr) {
        for (const Pose& t : action == geometry::Action::sit ? o.poses->sit : o.poses->lie) {
            templates.push_back(&t);
        }
    }
    if (templates.empty()) {
        templates.push_back(nullptr); // the built pose
    }
    // Every place with every template, the best max_goals kept.
    std::vector<std::pair<const geometry::Affordance*, const Pose*>> combos;
    for (std::size_t k = 0; k < places.size() && static_cast<int>(k) < o.max_goals; ++k) {
        for (const Pose* t : templates) {
            combos.emplace_back(&places[k], t);
        }
    }
    // One goal body: lowered onto the place, settled, scored. Lying, the pelvis may be moved
    // `shift` toward the head and the knees drawn up by `bend`.
    const auto settle = [&](const geometry::Affordance& aff, const Pose* tmpl, double bend, double shift) {
        // While settling, the shins point forward (knees at 35°) so the feet cannot reach the floor
        // before the seat does; the knees are set for the floor afterwards.
        const auto make = [&](const Eigen::Vector3d& pelvis) {
            return action == geometry::Action::sit ? seated_pose(s, pelvis, aff.facing, 0.6, tmpl)
                                                   : knees_up(lying_pose(s, pelvis, aff.facing, tmpl), bend);
        };
        // Lower from well above the surface until the contact vertices touch it.
        // Seated: start over the middle of the seat (the buttocks reach ~10 cm behind the hip joints
        // and would catch the top of a backrest) and slide back after touching down.
        Eigen::Vector3d pelvis =
            aff.pelvis + Eigen::Vector3d(shift * aff.facing.x(), shift * aff.facing.y(), 0.35);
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
                const Pose q = seated_pose(s, pelvis, aff.facing, knee, tmpl);
                const Eigen::Matrix3Xd v = body.vertices(body.joints(q));
                const double low = v.row(2).minCoeff();
                const Fit fq = fit(body, q, sdf, action);
                const double err = 0.2 * std::abs(low) + 10.0 * std::max(0.0, fq.penetration - f.penetration);
                if (err < best_err) {
                    best_err = err;
                    best = knee;
                }
            }
            g.pose = seated_pose(s, pelvis, aff.facing, best, tmpl);
            f = fit(body, g.pose, sdf, action);
        }
        g.penetration = f.penetration;
        g.gap = f.gap;
        g.score = aff.score * std::clamp(1.0 - f.penetration / 0.03, 0.0, 1.0) *
                  std::clamp(1.0 - f.gap / 0.05, 0.0, 1.0);
        return g;
    };
    for (const auto& [aff_ptr, tmpl] : combos) {
        GoalBody g = settle(*aff_ptr, tmpl, 0.0, 0.0);
        // Lying on a sofa the body is often longer than the cushions between the armrests: its
        // shins go into the one at its feet. Move it toward the head, and draw the knees up.
        if (action == geometry::Action::lie && (g.penetration > o.contact || g.gap > 2 * o.contact)) {
            for (const double bend : {0.0, 0.9, 1.6}) {
                for (const double shift : {0.0, 0.1, 0.2}) {
                    if (bend > 0.0 || shift > 0.0) {
                        GoalBody other = settle(*aff_ptr, tmpl, bend, shift);
                        if (other.score > g.score) {
                            g = std::move(other);
                        }
                    }
                }
            }
        }
        out.push_back(std::move(g));
    }
    std::stable_sort(out.begin(), out.end(),
                     [](const GoalBody& x, const GoalBody& y) { return x.score > y.score; });
    if (static_cast<int>(out.size()) > o.max_goals) {
        out.resize(static_cast<std::size_t>(o.max_goals));
    }
    return out;
}

// ---------------------------------------------------------------------------------------------
// Goal poses from motion capture

GoalPoses extract_goal_poses(const MocapDataset& data, const BodyModel& body)
{
    GoalPoses out;
    const WindowSet& w = data.primitives;
    for (std::size_t c = 0; c < data.clips.size(); ++c) {
        const ClipInfo& clip = data.clips[c];
        const bool sit = (clip.tags & label::sit) != 0, lie = (clip.tags & label::lie) != 0;
        if (!clip.variant.empty() || (!sit && !lie)) {
            continue;
        }
        double lowest = std::numeric_limits<double>::max();
        Pose best;
        for (std::size_t k = 0; k < w.size(); ++k) {
            if (w.windows[k].clip != static_cast<int>(c)) {
                continue;
            }
            for (int f = 0; f < w.length; ++f) {
                const Pose p = w.world_pose(k, f);
                if (p.root.z() < lowest) {
                    lowest = p.root.z();
                    best = p;
                }
            }
        }
        if (lowest == std::numeric_limits<double>::max()) {
            continue;
        }
        const JointTransforms j = body.joints(best);
        const Eigen::Vector3d spine = j.position[static_cast<std::size_t>(index(Joint::neck))] -
                                      j.position[static_cast<std::size_t>(index(Joint::pelvis))];
        const double up = spine.normalized().z();
        Eigen::Vector2d heading;
        // Lying flat only: a body propped on its elbows makes a goal that floats over the bed.
        if (lie && up < 0.5 && lowest < 0.2) {
            heading = spine.head<2>(); // feet → head
        } else if (sit && up > 0.7 && lowest > 0.3 && lowest < 0.75) {
            heading = BodyFrame::from_joints(j).rotation.col(1).head<2>();
        } else {
            continue;
        }
        if (heading.norm() < 1e-6) {
            continue;
        }
        Pose t = best;
        t.local[0] =
            Eigen::Quaterniond(Eigen::AngleAxisd(-yaw_of(heading.normalized()), Eigen::Vector3d::UnitZ())) *
            best.local[0];
        t.root.setZero();
        (lie && up < 0.5 && lowest < 0.2 ? out.lie : out.sit).push_back(t);
    }
    return out;
}

namespace {

nlohmann::json pose_json(const Pose& p)
{
    nlohmann::json r = nlohmann::json::array();
    for (const auto& q : p.local) {
        r.push_back({q.w(), q.x(), q.y(), q.z()});
    }
    return r;
}

} // namespace

void write_goal_poses(const std::filesystem::path& file, const GoalPoses& poses)
{
    nlohmann::json j;
    j["format"] = "inhabit-goal-poses";
    j["version"] = 1;
    j["joints"] = kNumJoints;
    for (const auto& [name, list] : {std::pair{"sit", &poses.sit}, {"lie", &poses.lie}}) {
        j[name] = nlohmann::json::array();
        for (const Pose& p : *list) {
            j[name].push_back(pose_json(p));
        }
    }
    geometry::write_atomically(file, "goal poses", [&](std::ostream& s) { s << j.dump(1) << '\n'; });
}

GoalPoses read_goal_poses(const std::filesystem::path& file)
{
    std::ifstream in(file);
    if (!in) {
        throw MotionError(fmt::format("goal poses: cannot read '{}'", file.string()));
    }
    GoalPoses out;
    try {
        const nlohmann::json j = nlohmann::json::parse(in);
        if (j.at("format") != "inhabit-goal-poses" || j.at("version") != 1 || j.at("joints") != kNumJoints) {
            throw MotionError("not a version-1 goal pose file of this skeleton");
        }
        for (const auto& [name, list] : {std::pair{"sit", &out.sit}, {"lie", &out.lie}}) {
            for (const auto& pj : j.at(name)) {
                Pose p;
                if (pj.size() != static_cast<std::size_t>(kNumJoints)) {
                    throw MotionError("a pose without one rotation per joint");
                }
                for (int k = 0; k < kNumJoints; ++k) {
                    const auto& q = pj.at(static_cast<std::size_t>(k));
                    Eigen::Quaterniond r(q.at(0).get<double>(), q.at(1).get<double>(), q.at(2).get<double>(),
                                         q.at(3).get<double>());
                    if (!r.coeffs().allFinite() || std::abs(r.norm() - 1.0) > 1e-3) {
                        throw MotionError("a rotation that is not a unit quaternion");
                    }
                    p.local[static_cast<std::size_t>(k)] = r.normalized();
                }
                list->push_back(p);
            }
        }
    } catch (const MotionError& e) {
        throw MotionError(fmt::format("goal poses '{}': {}", file.string(), e.what()));
    } catch (const nlohmann::json::exception& e) {
        throw MotionError(fmt::format("goal poses '{}' is damaged: {}", file.string(), e.what()));
    }
    return out;
}

} // namespace inhabit::motion
