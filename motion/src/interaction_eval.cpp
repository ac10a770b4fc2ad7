// Tables 2-3 of the paper (reference §8) for our models: interactions on unseen objects, and whole
// activity sequences in unseen furnished rooms.
#include <inhabit/geometry/assets.hpp>
#include <inhabit/geometry/furniture.hpp>
#include <inhabit/geometry/scene_io.hpp>
#include <inhabit/motion/error.hpp>
#include <inhabit/motion/interaction_eval.hpp>
#include <inhabit/motion/retarget.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <deque>
#include <numbers>
#include <random>

#include "locomotion_step.hpp"

namespace inhabit::motion {

namespace fs = std::filesystem;

namespace {
constexpr double kSmplxVertices = 10475.0;
} // namespace

PenetrationStats motion_penetration(const BodyModel& body,
                                    const std::vector<const geometry::SdfGrid*>& objects,
                                    const Motion& motion)
{
    PenetrationStats s;
    if (motion.frames.empty()) {
        return s;
    }
    Eigen::VectorXf nearest, values;
    for (const Pose& p : motion.frames) {
        const Eigen::Matrix3Xf v = body.vertices(body.joints(p)).cast<float>();
        nearest = v.row(2).transpose(); // the floor: below z = 0 is inside
        values.resize(v.cols());
        for (const geometry::SdfGrid* sdf : objects) {
            if (sdf != nullptr) {
                sdf->sample(v, values);
                nearest = nearest.cwiseMin(values);
            }
        }
        const double frame = -static_cast<double>(nearest.cwiseMin(0.0f).sum());
        s.mean += frame;
        s.max = std::max(s.max, frame);
    }
    s.mean /= static_cast<double>(motion.frames.size());
    const double scale = kSmplxVertices / static_cast<double>(body.num_vertices());
    s.mean_smplx = s.mean * scale;
    s.max_smplx = s.max * scale;
    return s;
}

std::vector<InteractionObject> evaluation_objects(const BodyModel& body, geometry::Action action,
                                                  int parametric, const fs::path& assets, int real,
                                                  const GoalPoses* poses, std::uint64_t seed)
{
    using geometry::Category;
    using geometry::FurnitureType;
    const bool sit = action == geometry::Action::sit;
    std::vector<InteractionObject> out;
    const std::vector<FurnitureType> kinds =
        sit ? std::vector<FurnitureType>{FurnitureType::chair, FurnitureType::armchair, FurnitureType::sofa,
                                         FurnitureType::stool, FurnitureType::l_sofa}
            : std::vector<FurnitureType>{FurnitureType::bed, FurnitureType::sofa, FurnitureType::l_sofa};
    for (int i = 0, tries = 0; static_cast<int>(out.size()) < parametric && tries < 10 * parametric + 10;
         ++tries) {
        const FurnitureType kind = kinds[static_cast<std::size_t>(tries) % kinds.size()];
        const std::uint64_t s = seed + static_cast<std::uint64_t>(tries);
        InteractionObject obj =
            interaction_object(body, geometry::make_furniture(kind, s).mesh, action,
                               fmt::format("parametric {} {}", geometry::to_string(kind), s), 64, 3, poses);
        if (!obj.goals.empty()) {
            out.push_back(std::move(obj));
            ++i;
        }
    }
    if (real <= 0 || assets.empty() || !fs::exists(assets / "INDEX.tsv")) {
        return out;
    }
    const geometry::AssetIndex index = geometry::load_asset_index(assets);
    const std::vector<Category> categories =
        sit ? std::vector<Category>{Category::chair, Category::armchair, Category::sofa, Category::stool,
                                    Category::bench}
            : std::vector<Category>{Category::bed, Category::sofa};
    // Round-robin over the categories so every kind is in the set.
    std::vector<std::vector<const geometry::Asset*>> pools;
    for (const Category c : categories) {
        pools.push_back(index.of(c));
    }
    int added = 0;
    for (std::size_t k = 0; added < real; ++k) {
        bool any = false;
        for (const auto& pool : pools) {
            if (k >= pool.size() || added >= real) {
                continue;
            }
            any = true;
            const geometry::Asset& a = *pool[k];
            geometry::MeshLoadOptions lo;
            lo.up = a.up;
            lo.scale = a.scale;
            lo.recentre = true;
            InteractionObject obj = interaction_object(
                body, geometry::load_mesh_file(a.file, lo).mesh, action,
                a.file.parent_path().filename().string() + "/" + a.file.filename().string(), 64, 3, poses);
            if (!obj.goals.empty()) {
                out.push_back(std::move(obj));
                ++added;
            }
        }
        if (!any) {
            break;
        }
    }
    return out;
}

InteractionEvalRow evaluate_interaction(const InteractionPolicy& policy,
                                        const std::vector<InteractionObject>& objects,
                                        const InteractionEvalOptions& o, const std::string& name)
{
    const BodyModel& body = policy.primitives().body();
    InteractionEvalRow row;
    row.name = name;
    double compute = 0, motion_seconds = 0;
    std::uint64_t episode = 0;
    for (const InteractionObject& obj : objects) {
        if (obj.goals.empty()) {
            continue;
        }
        ++row.objects;
        std::mt19937_64 rng(o.seed * 7919u + std::hash<std::string>{}(obj.name));
        std::uniform_real_distribution<double> u(-std::numbers::pi, std::numbers::pi);
        for (int k = 0; k < o.starts_per_object; ++k) {
            const std::size_t g = static_cast<std::size_t>(k) % obj.goals.size();
            const GoalBody& goal = obj.goals[g];
            const Eigen::Vector2d at =
                detail::interaction_start(body, goal, obj.approach[g], obj.sdf, o.start, rng);
            const Pose start = standing_pose(body.skeleton(), at.x(), at.y(), u(rng));
            const InteractionResult down =
                policy.run({start}, interaction_goal(body, goal.pose, &obj.sdf), o.settle,
                           o.seed + 104729u * ++episode, o.success_distance);
            Motion m = down.motion;
            const Pose held = m.frames.back();
            const int hold = static_cast<int>(std::lround(o.hold_seconds * 40.0));
            m.frames.insert(m.frames.end(), static_cast<std::size_t>(hold), held);
            const Eigen::Vector2d stand_at = goal.pose.root.head<2>() + o.stand_distance * obj.approach[g];
            const std::vector<Pose> seed(m.frames.end() - 2, m.frames.end());
            const InteractionResult up =
                policy.run(seed, standing_goal(body, stand_at, obj.approach[g], &obj.sdf), o.stand,
                           o.seed + 104729u * episode + 1, o.stand_success_distance);
            m.frames.insert(m.frames.end(), up.motion.frames.begin() + 2, up.motion.frames.end());
            const double moving = m.duration() - hold / 40.0;
            row.time += moving;
            row.contact += foot_contact_score(body.skeleton(), m);
            const PenetrationStats p = motion_penetration(body, {&obj.sdf}, m);
            row.penetration.mean += p.mean;
            row.penetration.max += p.max;
            row.penetration.mean_smplx += p.mean_smplx;
            row.penetration.max_smplx += p.max_smplx;
            row.success += down.reached ? 1.0 : 0.0;
            const Eigen::Vector3d off = down.motion.frames.back().root - goal.pose.root;
            row.seated += off.head<2>().norm() < 0.15 && std::abs(off.z()) < 0.1 ? 1.0 : 0.0;
            row.stand_success += down.reached && up.reached ? 1.0 : 0.0;
            row.final_distance += down.final_distance;
            compute += down.seconds + up.seconds;
            motion_seconds += moving;
            ++row.episodes;
        }
    }
    if (row.episodes == 0) {
        throw MotionError("interaction evaluation: no object with a goal body");
    }
    const double n = row.episodes;
    for (double* v :
         {&row.time, &row.contact, &row.penetration.mean, &row.penetration.max, &row.penetration.mean_smplx,
          &row.penetration.max_smplx, &row.success, &row.seated, &row.stand_success, &row.final_distance}) {
        *v /= n;
    }
    row.compute_per_motion_second = compute / std::max(motion_seconds, 1e-9);
    return row;
}

SequenceEvalRow evaluate_sequences(const ActivityModels& models, const SequenceEvalOptions& o,
                                   const std::string& name)
{
    if (!models.locomotion) {
        throw MotionError("sequence evaluation: no locomotion model");
    }
    const BodyModel& body = models.locomotion->primitives().body();
    SequenceEvalRow row;
    row.name = name;
    double compute = 0, motion_seconds = 0;
    double sat = 0, sits = 0, lay = 0, lies = 0, stood = 0, stands = 0;
    constexpr std::array<Joint, 4> feet{Joint::left_ankle, Joint::left_foot, Joint::right_ankle,
                                        Joint::right_foot};
    for (int i = 0; i < o.rooms; ++i) {
        const std::uint64_t room_seed = o.first_seed + static_cast<std::uint64_t>(i);
        const geometry::Scene scene = geometry::generate_room(room_seed, o.room);
        const geometry::SceneNavmeshes nav = geometry::build_scene_navmeshes(scene, 0.2, 0.05);
        if (nav.loose.empty()) {
            continue;
        }
        std::deque<geometry::SdfGrid> sdfs; // stable addresses for the activity scene
        std::deque<geometry::Affordances> found;
        ActivityScene as;
        as.navmeshes = &nav;
        std::vector<std::string> seats, beds;
        std::vector<const geometry::SdfGrid*> grids;
        for (const geometry::SceneObject& so : scene.objects) {
            ActivityObject ao;
            ao.id = so.id;
            const geometry::AABB b = so.mesh.bounds();
            ao.centre = ((b.min + b.max) / 2).head<2>();
            if (so.interactable) {
                found.push_back(geometry::find_affordances(so.mesh));
                if (found.back().can(geometry::Action::sit) || found.back().can(geometry::Action::lie)) {
                    geometry::SdfOptions sopt;
                    sopt.resolution = 64;
                    sdfs.push_back(geometry::build_sdf(so.mesh, sopt, so.id));
                    ao.sdf = &sdfs.back();
                    ao.affordances = &found.back();
                    grids.push_back(ao.sdf);
                    if (found.back().can(geometry::Action::lie) && models.lie) {
                        beds.push_back(so.id);
                    } else if (found.back().can(geometry::Action::sit) && models.sit) {
                        seats.push_back(so.id);
                    }
                }
            }
            as.objects.push_back(std::move(ao));
        }
        std::vector<Activity> acts;
        for (std::size_t k = 0; k < std::min<std::size_t>(seats.size(), 2); ++k) {
            for (Activity a : {Activity::walk_to(seats[k]), Activity::sit_on(seats[k]),
                               Activity::wait(o.hold_seconds), Activity::stand_up()}) {
                acts.push_back(std::move(a));
            }
        }
        if (!beds.empty()) {
            for (Activity a : {Activity::walk_to(beds.front()), Activity::lie_on(beds.front()),
                               Activity::wait(o.hold_seconds)}) {
                acts.push_back(std::move(a));
            }
        }
        if (acts.empty()) {
            continue;
        }
        std::mt19937_64 rng(o.seed * 15485863u + room_seed);
        const std::vector<double> area = detail::cumulative_areas(nav.loose);
        const Eigen::Vector2d at = detail::random_point(nav.loose, area, rng);
        std::uniform_real_distribution<double> u(-std::numbers::pi, std::numbers::pi);
        const Pose start = standing_pose(body.skeleton(), at.x(), at.y(), u(rng));
        const SequenceResult r = run_sequence(models, as, {start}, acts, o.sequence, o.seed + room_seed);
        double walk_frames = 0, walk_in = 0;
        bool walks = true;
        for (const StageReport& s : r.stages) {
            const auto count = [&](double& reached, double& total) {
                total += 1;
                reached += s.reached ? 1.0 : 0.0;
            };
            if (s.kind == ActivityKind::sit_on) {
                count(sat, sits);
            } else if (s.kind == ActivityKind::lie_on) {
                count(lay, lies);
            } else if (s.kind == ActivityKind::stand_up && s.frames > 0) {
                count(stood, stands);
            }
            walks = walks && (s.reached || s.kind != ActivityKind::walk_to);
            if (s.kind != ActivityKind::walk_to) {
                continue;
            }
            for (std::size_t t = s.first_frame; t < s.first_frame + s.frames; ++t) {
                const JointTransforms j = body.joints(r.motion.frames[t]);
                walk_in += std::all_of(feet.begin(), feet.end(),
                                       [&](Joint f) {
                                           return nav.tight.is_walkable(
                                               j.position[static_cast<std::size_t>(index(f))].head<2>());
                                       })
                               ? 1.0
                               : 0.0;
                ++walk_frames;
            }
        }
        ++row.sequences;
        row.activities += static_cast<double>(acts.size());
        row.time += r.motion.duration();
        row.contact += foot_contact_score(body.skeleton(), r.motion);
        row.in_navmesh += walk_frames > 0 ? walk_in / walk_frames : 1.0;
        const PenetrationStats p = motion_penetration(body, grids, r.motion);
        row.penetration.mean += p.mean;
        row.penetration.max += p.max;
        row.penetration.mean_smplx += p.mean_smplx;
        row.penetration.max_smplx += p.max_smplx;
        row.complete += r.complete ? 1.0 : 0.0;
        // Ran to the end: no walk stopped it and every activity has its stage.
        std::size_t last_activity = 0;
        for (const StageReport& s : r.stages) {
            last_activity = std::max(last_activity, s.activity);
        }
        row.finished += walks && !r.stages.empty() && last_activity + 1 == acts.size() ? 1.0 : 0.0;
        compute += r.seconds;
        motion_seconds += r.motion.duration();
    }
    if (row.sequences == 0) {
        throw MotionError("sequence evaluation: no room with an object to sit or lie on");
    }
    const double n = row.sequences;
    for (double* v : {&row.activities, &row.time, &row.contact, &row.in_navmesh, &row.penetration.mean,
                      &row.penetration.max, &row.penetration.mean_smplx, &row.penetration.max_smplx,
                      &row.complete, &row.finished}) {
        *v /= n;
    }
    row.sat = sits > 0 ? sat / sits : 0.0;
    row.lay = lies > 0 ? lay / lies : 0.0;
    row.stood = stands > 0 ? stood / stands : 0.0;
    row.compute_per_motion_second = compute / std::max(motion_seconds, 1e-9);
    return row;
}

} // namespace inhabit::motion
