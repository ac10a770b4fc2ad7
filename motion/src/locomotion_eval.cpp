// The paper's Table 1 protocol (reference §8): random unseen rooms, random start/goal pairs, the
// walk synthesized with the tree search, metrics on joints, feet and body vertices.
#include <inhabit/geometry/path.hpp>
#include <inhabit/motion/error.hpp>
#include <inhabit/motion/locomotion.hpp>
#include <inhabit/motion/retarget.hpp>

#include <fmt/format.h>

#include <cmath>
#include <numbers>
#include <random>

#include "locomotion_step.hpp"

namespace inhabit::motion {

namespace {

struct EvalPair {
    Eigen::Vector2d start, goal;
    double yaw = 0;
};

struct EvalScene {
    geometry::SceneNavmeshes navmeshes;
    std::vector<EvalPair> pairs;
};

std::vector<EvalScene> eval_scenes(const LocomotionEvalOptions& o)
{
    std::vector<EvalScene> out;
    for (int i = 0; i < o.scenes.scenes; ++i) {
        const std::uint64_t seed = o.scenes.first_seed + static_cast<std::uint64_t>(i);
        EvalScene es;
        es.navmeshes = geometry::build_scene_navmeshes(geometry::generate_room(seed, o.scenes.room),
                                                       o.scenes.loose_radius, o.tight_radius);
        if (es.navmeshes.loose.empty()) {
            continue;
        }
        std::mt19937_64 rng(o.seed * 104729u + seed);
        std::uniform_real_distribution<double> u(-std::numbers::pi, std::numbers::pi);
        const std::vector<double> area = detail::cumulative_areas(es.navmeshes.loose);
        geometry::PathQuery query(es.navmeshes.loose);
        for (int attempt = 0; attempt < 400 && static_cast<int>(es.pairs.size()) < o.pairs_per_scene;
             ++attempt) {
            EvalPair p{detail::random_point(es.navmeshes.loose, area, rng),
                       detail::random_point(es.navmeshes.loose, area, rng), u(rng)};
            const geometry::PathResult path = query.find(p.start, p.goal);
            if (path.found() && path.length >= o.min_path && path.length <= o.max_path) {
                es.pairs.push_back(p);
            }
        }
        out.push_back(std::move(es));
    }
    return out;
}

} // namespace

LocomotionEvalRow evaluate_locomotion(const Locomotion& model, const LocomotionEvalOptions& o,
                                      const std::string& name)
{
    const BodyModel& body = model.primitives().body();
    const std::vector<EvalScene> scenes = eval_scenes(o);
    LocomotionEvalRow row;
    row.name = name;
    double compute = 0.0, motion_seconds = 0.0;
    constexpr std::array<Joint, 4> feet{Joint::left_ankle, Joint::left_foot, Joint::right_ankle,
                                        Joint::right_foot};
    std::uint64_t episode = 0;
    for (const EvalScene& s : scenes) {
        for (const EvalPair& p : s.pairs) {
            const Pose start = standing_pose(body.skeleton(), p.start.x(), p.start.y(), p.yaw);
            const WalkResult w =
                model.walk(s.navmeshes, {start}, p.goal, o.search, o.seed + 7919u * ++episode);
            const auto frames = w.motion.frames.size();
            double min_d = std::numeric_limits<double>::max(), last_d = 0.0, feet_in = 0.0, verts_in = 0.0;
            int vert_frames = 0;
            for (std::size_t t = 0; t < frames; ++t) {
                const JointTransforms j = body.joints(w.motion.frames[t]);
                double d = std::numeric_limits<double>::max();
                for (const auto& q : j.position) {
                    d = std::min(d, (q.head<2>() - p.goal).norm());
                }
                min_d = std::min(min_d, d);
                last_d = d;
                feet_in += std::all_of(feet.begin(), feet.end(),
                                       [&](Joint f) {
                                           return s.navmeshes.tight.is_walkable(
                                               j.position[static_cast<std::size_t>(index(f))].head<2>());
                                       })
                               ? 1.0
                               : 0.0;
                // Every 4th frame for the body vertices: 4294 point tests per frame.
                if (t % 4 == 0) {
                    const Eigen::Matrix3Xd v = body.vertices(j);
                    int inside = 0;
                    for (Eigen::Index c = 0; c < v.cols(); ++c) {
                        inside += s.navmeshes.tight.is_walkable(v.col(c).head<2>()) ? 1 : 0;
                    }
                    verts_in += static_cast<double>(inside) / static_cast<double>(v.cols());
                    ++vert_frames;
                }
            }
            row.time += w.motion.duration();
            row.min_distance += min_d;
            row.final_distance += last_d;
            row.contact += foot_contact_score(body.skeleton(), w.motion);
            row.in_navmesh_feet += feet_in / static_cast<double>(std::max<std::size_t>(frames, 1));
            row.in_navmesh_vertices += verts_in / std::max(vert_frames, 1);
            row.success += min_d < 0.2 ? 1.0 : 0.0;
            compute += w.seconds;
            motion_seconds += w.motion.duration();
            ++row.episodes;
        }
    }
    if (row.episodes == 0) {
        throw MotionError("locomotion evaluation: no start/goal pair found in the test scenes");
    }
    const double n = row.episodes;
    for (double* v : {&row.time, &row.min_distance, &row.final_distance, &row.contact, &row.in_navmesh_feet,
                      &row.in_navmesh_vertices, &row.success}) {
        *v /= n;
    }
    row.compute_per_motion_second = compute / std::max(motion_seconds, 1e-9);
    return row;
}

} // namespace inhabit::motion
