#include <inhabit/idl/dds.hpp>
#include <inhabit/motion/body.hpp>
#include <inhabit/motion/error.hpp>
#include <inhabit/server/synthesizer.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>

namespace inhabit::server {

namespace fs = std::filesystem;
namespace im = inhabit::motion;

namespace {

struct Cancelled {};
struct Unreached {
    std::string message;
};

msg::Vec3 vec3(const Eigen::Vector3d& v)
{
    msg::Vec3 o;
    o.x(v.x());
    o.y(v.y());
    o.z(v.z());
    return o;
}

msg::Quat quat(const Eigen::Quaterniond& q)
{
    msg::Quat o;
    o.w(q.w());
    o.x(q.x());
    o.y(q.y());
    o.z(q.z());
    return o;
}

// Turns the canonical body's poses into the character's frames: the same joint rotations on the
// character's skeleton, the pelvis raised or lowered by the ratio of pelvis heights (the path on
// the floor is kept), foot contacts and markers from the character's own body. Holds back one
// frame so the request's final frame can carry `last` — except the start pose, which goes out at
// once: a client sees the character within milliseconds of its request.
class Emitter {
public:
    Emitter(const msg::SynthesisRequest& r, const im::Skeleton& canonical, FrameOutput& out,
            const std::atomic<bool>& stop)
        : request_(r), out_(out), stop_(stop),
          body_(im::BodyShape{r.character().height(), r.character().build()}),
          height_ratio_(body_.skeleton().pelvis_height() / canonical.pelvis_height())
    {
        for (int side = 0; side < 2; ++side) {
            rest_foot_z_[side] = body_.skeleton().rest[static_cast<std::size_t>(foot_joint(side))].z();
        }
    }

    void push(const im::Pose& canonical, std::uint32_t task)
    {
        if (stop_.load()) {
            throw Cancelled{};
        }
        tail_.push_back(canonical);
        if (tail_.size() > 2) {
            tail_.erase(tail_.begin());
        }
        im::Pose p = canonical;
        p.root.z() *= height_ratio_;
        const im::JointTransforms j = body_.joints(p);

        msg::MotionFrame f;
        f.api_version(msg::CURRENT_API);
        f.request_id(request_.request_id());
        f.character_id(request_.character().character_id());
        f.frame_index(count_);
        f.time(count_ / kFps);
        f.root_position(vec3(p.root));
        f.root_orientation(quat(p.local[0]));
        std::vector<msg::Quat> rotations;
        rotations.reserve(im::kNumJoints);
        for (const auto& q : p.local) {
            rotations.push_back(quat(q));
        }
        f.joint_rotations(std::move(rotations));
        if (request_.include_markers()) {
            const im::Markers m = body_.markers(j);
            std::vector<msg::Vec3> markers;
            markers.reserve(im::kNumMarkers);
            for (int k = 0; k < im::kNumMarkers; ++k) {
                markers.push_back(vec3(m.col(k)));
            }
            f.markers(std::move(markers));
        }
        f.task_index(task);
        last_task_ = task;
        // The foot-lock rule (foot_lock.hpp): low and slow is planted.
        bool contact[2];
        for (int side = 0; side < 2; ++side) {
            const Eigen::Vector3d& at = j.position[static_cast<std::size_t>(foot_joint(side))];
            const double speed = have_previous_ ? (at - previous_foot_[side]).head<2>().norm() * kFps : 0.0;
            contact[side] = at.z() < rest_foot_z_[side] + 0.06 && speed < 1.0;
            previous_foot_[side] = at;
        }
        have_previous_ = true;
        f.left_foot_contact(contact[0]);
        f.right_foot_contact(contact[1]);
        if (pending_) {
            out_.frame(*pending_);
        }
        if (count_ == 0) {
            out_.frame(f);
        } else {
            pending_ = std::move(f);
        }
        ++count_;
    }

    /// Publishes the held frame; `last` when the request completed.
    void finish(bool last)
    {
        if (last && !pending_) { // only the start pose went out: hold it one more frame to end the stream
            push(tail_.back(), last_task_);
        }
        if (pending_) {
            pending_->last(last);
            out_.frame(*pending_);
            pending_.reset();
        }
    }

    std::uint32_t count() const { return count_; }
    static constexpr double kFps = 40.0;

private:
    static int foot_joint(int side)
    {
        return im::index(side == 0 ? im::Joint::left_foot : im::Joint::right_foot);
    }

    const msg::SynthesisRequest& request_;
    FrameOutput& out_;
    const std::atomic<bool>& stop_;
    im::BodyModel body_;
    double height_ratio_;
    double rest_foot_z_[2] = {0, 0};
    Eigen::Vector3d previous_foot_[2];
    bool have_previous_ = false;
    std::vector<im::Pose> tail_;
    std::optional<msg::MotionFrame> pending_;
    std::uint32_t count_ = 0;
    std::uint32_t last_task_ = 0;
};

} // namespace

Synthesizer Synthesizer::load(const fs::path& models_dir)
{
    return Synthesizer(im::ActivityModels::load(models_dir));
}

Synthesizer::Synthesizer(im::ActivityModels models) : models_(std::move(models))
{
}

namespace {

im::ActivityKind activity_kind(msg::TaskKind k)
{
    switch (k) {
    case msg::WALK_TO:
        return im::ActivityKind::walk_to;
    case msg::SIT_ON:
        return im::ActivityKind::sit_on;
    case msg::LIE_ON:
        return im::ActivityKind::lie_on;
    case msg::STAND_UP:
        return im::ActivityKind::stand_up;
    case msg::WAIT:
        return im::ActivityKind::wait;
    }
    throw std::invalid_argument(fmt::format("unknown task kind {}", static_cast<int>(k)));
}

im::Activity activity(const msg::Task& t)
{
    im::Activity a;
    a.kind = activity_kind(t.kind());
    a.point = Eigen::Vector2d(t.point().x(), t.point().y());
    a.object = t.object_id();
    a.seconds = t.seconds();
    return a;
}

} // namespace

std::optional<std::string> Synthesizer::unavailable(msg::TaskKind kind) const
{
    im::ActivityKind k;
    try {
        k = activity_kind(kind);
    } catch (const std::invalid_argument& e) {
        return std::string(e.what());
    }
    if (!models_.locomotion) { // every request starts standing and walks between its tasks
        return std::string("this server has no locomotion model (models/primitives_locomotion.pt and "
                           "models/policy_locomotion.pt); start inhabitd with --models pointing at them");
    }
    if (const auto why = models_.unavailable(k)) {
        return fmt::format("this server has {}; start inhabitd with --models pointing at them", *why);
    }
    return std::nullopt;
}

im::SearchOptions search_options(const msg::SearchBudget& b)
{
    im::SearchOptions o;
    if (b.root_samples() > 0) {
        o.root_samples = static_cast<int>(b.root_samples());
    }
    if (b.children() > 0) {
        o.children = static_cast<int>(b.children());
    }
    if (b.keep() > 0) {
        o.keep = static_cast<int>(b.keep());
    }
    if (b.max_primitives() > 0) {
        o.max_depth = static_cast<int>(b.max_primitives());
    }
    return o;
}

msg::SkeletonDescription Synthesizer::skeleton(const msg::SynthesisRequest& r, double fps)
{
    const im::Skeleton s = im::Skeleton::from_shape({r.character().height(), r.character().build()});
    msg::SkeletonDescription d;
    d.api_version(msg::CURRENT_API);
    d.request_id(r.request_id());
    d.character_id(r.character().character_id());
    d.fps(fps);
    std::vector<std::string> names;
    std::vector<std::int32_t> parents;
    std::vector<msg::Vec3> offsets;
    for (int j = 0; j < im::kNumJoints; ++j) {
        names.emplace_back(im::joint_name(j));
        parents.push_back(im::joint_parents()[static_cast<std::size_t>(j)]);
        offsets.push_back(vec3(s.offset[static_cast<std::size_t>(j)]));
    }
    d.joint_names(std::move(names));
    d.parents(std::move(parents));
    d.rest_offsets(std::move(offsets));
    if (r.include_markers()) {
        std::vector<std::string> markers;
        for (int m = 0; m < im::kNumMarkers; ++m) {
            markers.emplace_back(im::marker_name(m));
        }
        d.marker_names(std::move(markers));
    }
    return d;
}

SynthesisOutcome Synthesizer::run(const LoadedScene& scene, const msg::SynthesisRequest& r, FrameOutput& out,
                                  const std::atomic<bool>& stop) const
{
    const auto t0 = std::chrono::steady_clock::now();
    SynthesisOutcome outcome;
    const auto n_tasks = static_cast<double>(r.tasks().size());
    std::uint32_t task = 0;
    std::optional<Emitter> emitter;
    auto report = [&](double within) {
        out.progress(task, std::clamp((task + std::clamp(within, 0.0, 1.0)) / n_tasks, 0.0, 1.0),
                     emitter->count());
    };
    try {
        std::vector<im::Activity> activities;
        for (const auto& t : r.tasks()) {
            if (const auto why = unavailable(t.kind())) {
                throw std::runtime_error(*why); // validation should have caught it
            }
            activities.push_back(activity(t));
        }
        const im::Skeleton& canonical = models_.locomotion->primitives().body().skeleton();
        out.skeleton(skeleton(r, fps()));
        emitter.emplace(r, canonical, out, stop);
        const auto& c = r.character();
        const std::vector<im::Pose> start{
            im::standing_pose(canonical, c.start().x(), c.start().y(), c.heading())};
        im::SequenceOptions options;
        options.walk = search_options(r.budget());
        std::uint32_t reported = 0;
        const auto sink = [&](std::span<const im::Pose> frames, std::size_t, std::size_t activity,
                              double within) {
            task = static_cast<std::uint32_t>(activity);
            for (const im::Pose& p : frames) {
                emitter->push(p, task);
                if (emitter->count() >= reported + 20) {
                    reported = emitter->count();
                    report(within);
                }
            }
        };
        const im::SequenceResult seq =
            im::run_sequence(models_, scene.activity_scene(), start, activities, options, r.seed(), sink);
        const bool walked = std::all_of(seq.stages.begin(), seq.stages.end(), [](const im::StageReport& s) {
            return s.reached || s.kind != im::ActivityKind::walk_to;
        });
        if (!walked) {
            throw Unreached{seq.message};
        }
        task = static_cast<std::uint32_t>(r.tasks().size() - 1);
        emitter->finish(true);
        outcome.state = msg::DONE;
        outcome.message = fmt::format("{} tasks, {} frames", r.tasks().size(), emitter->count());
        if (!seq.complete) { // an interaction ended short of its goal body: the motion is still whole
            outcome.message += fmt::format("; {}", seq.message);
        }
    } catch (const Cancelled&) {
        emitter->finish(false);
        outcome.state = msg::CANCELLED;
        outcome.message = fmt::format("cancelled during task {}", task);
    } catch (const im::MotionError& e) {
        if (emitter) {
            emitter->finish(false);
        }
        outcome.state = msg::FAILED;
        outcome.error = msg::BAD_REQUEST;
        outcome.message = fmt::format("task {}: {}", task, e.what());
    } catch (const Unreached& e) {
        emitter->finish(false);
        outcome.state = msg::FAILED;
        outcome.error = msg::UNREACHABLE;
        outcome.message = e.message;
    } catch (const std::exception& e) {
        try {
            if (emitter) {
                emitter->finish(false);
            }
        } catch (...) { // the output itself failed; the status still goes out
        }
        outcome.state = msg::FAILED;
        outcome.error = msg::INTERNAL;
        outcome.message = fmt::format("internal error during task {}: {}", task, e.what());
    }
    outcome.frames = emitter ? emitter->count() : 0;
    outcome.motion_seconds = outcome.frames > 0 ? (outcome.frames - 1) / fps() : 0.0;
    outcome.compute_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return outcome;
}

} // namespace inhabit::server
