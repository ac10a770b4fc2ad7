#include <inhabit/geometry/path.hpp>
#include <inhabit/idl/dds.hpp>
#include <inhabit/motion/error.hpp>
#include <inhabit/motion/skeleton.hpp>
#include <inhabit/server/validate.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace inhabit::server {

namespace {

constexpr double kFps = 40.0; // frames per second of every synthesized motion

Rejection bad(std::string m)
{
    return {msg::BAD_REQUEST, std::move(m), std::nullopt};
}

bool finite(const msg::Vec2& v)
{
    return std::isfinite(v.x()) && std::isfinite(v.y());
}

bool in_range(const msg::Vec2& v)
{
    return std::abs(v.x()) <= kMaxCoordinate && std::abs(v.y()) <= kMaxCoordinate;
}

std::string object_list(const geometry::Scene& s)
{
    std::string out;
    for (const auto& o : s.objects) {
        out += (out.empty() ? "" : ", ") + o.id;
    }
    return out.empty() ? "none" : out;
}

} // namespace

std::optional<Rejection> api_mismatch(std::uint16_t api_version)
{
    if (api_version == msg::CURRENT_API) {
        return std::nullopt;
    }
    return bad(fmt::format("api_version {}: this server speaks version {}; update the client", api_version,
                           msg::CURRENT_API));
}

std::optional<Rejection> validate_request(const msg::SynthesisRequest& r, const RequestLimits& lim)
{
    if (auto why = api_mismatch(r.api_version())) {
        return why;
    }
    for (const auto& [what, id] : {std::pair{"request_id", &r.request_id()},
                                   {"client_id", &r.client_id()},
                                   {"character_id", &r.character().character_id()}}) {
        if (id->size() > msg::MAX_ID_LENGTH) {
            return bad(fmt::format("{} of {} characters (at most {})", what, id->size(), msg::MAX_ID_LENGTH));
        }
    }
    if (r.request_id().empty()) {
        return bad("request_id is empty: give every request an id to follow its status and frames");
    }
    if (r.tasks().empty()) {
        return bad(
            "the task list is empty: give at least one task (walk_to, sit_on, lie_on, stand_up, wait)");
    }
    if (r.tasks().size() > msg::MAX_TASKS) {
        return bad(fmt::format("{} tasks; at most {} per request", r.tasks().size(), msg::MAX_TASKS));
    }
    const auto& c = r.character();
    try {
        motion::validate(motion::BodyShape{c.height(), c.build()});
    } catch (const motion::MotionError& e) {
        return bad(fmt::format("character: {}", e.what()));
    }
    if (!finite(c.start()) || !std::isfinite(c.heading())) {
        return bad("character: the start position or heading is NaN or infinite");
    }
    if (!in_range(c.start()) || std::abs(c.heading()) > 1e3) {
        return bad(fmt::format("character: the start ({:.4g}, {:.4g}) or heading {:.4g} is out of range "
                               "(coordinates within ±{:.0f} m, heading in radians)",
                               c.start().x(), c.start().y(), c.heading(), kMaxCoordinate));
    }
    const auto& b = r.budget();
    if (b.root_samples() > lim.max_root_samples || b.children() > lim.max_children ||
        b.keep() > lim.max_keep || b.max_primitives() > lim.max_primitives) {
        return bad(fmt::format(
            "search budget {} / {} × {}, {} primitives exceeds this server's limits {} / {} × {}, {}",
            b.root_samples(), b.children(), b.keep(), b.max_primitives(), lim.max_root_samples,
            lim.max_children, lim.max_keep, lim.max_primitives));
    }
    double waits = 0;
    for (std::size_t i = 0; i < r.tasks().size(); ++i) {
        const msg::Task& t = r.tasks()[i];
        const std::string where = fmt::format("task {} ({})", i, dds::task_name(t.kind()));
        switch (t.kind()) {
        case msg::WALK_TO:
            if (t.object_id().empty() && !finite(t.point())) {
                return bad(where + ": the point is NaN or infinite");
            }
            if (t.object_id().empty() && !in_range(t.point())) {
                return bad(fmt::format("{}: the point ({:.4g}, {:.4g}) is out of range (coordinates within "
                                       "±{:.0f} m)",
                                       where, t.point().x(), t.point().y(), kMaxCoordinate));
            }
            break;
        case msg::SIT_ON:
        case msg::LIE_ON:
            if (t.object_id().empty()) {
                return bad(where + ": name the object (its id in the scene info)");
            }
            break;
        case msg::STAND_UP:
            break;
        case msg::WAIT:
            if (!std::isfinite(t.seconds()) || t.seconds() <= 0.0 || t.seconds() > lim.max_wait_seconds) {
                return bad(
                    fmt::format("{}: {} s; give 0 < seconds ≤ {}", where, t.seconds(), lim.max_wait_seconds));
            }
            waits += t.seconds();
            break;
        default:
            return bad(fmt::format("task {}: unknown task kind {}", i, static_cast<int>(t.kind())));
        }
        if (t.object_id().size() > msg::MAX_ID_LENGTH) {
            return bad(where + ": object id too long");
        }
    }
    if (waits * kFps > lim.max_frames) {
        return bad(fmt::format("the waits add up to {:.0f} s of motion; a request makes at most {} frames "
                               "({:.0f} s at {:.0f} fps): split it into several requests",
                               waits, lim.max_frames, lim.max_frames / kFps, kFps));
    }
    return std::nullopt;
}

std::optional<Rejection> validate_in_scene(const msg::SynthesisRequest& r, const LoadedScene& s,
                                           const RequestLimits& lim)
{
    // Points far outside the scene are answered from the point pulled into the scene's bounds,
    // before any path query: one at 1e9 m took seconds and named a wrong closest point.
    const geometry::AABB bounds = s.scene.bounds();
    auto outside = [&](const Eigen::Vector2d& p) {
        return p.x() < bounds.min.x() - lim.scene_margin || p.x() > bounds.max.x() + lim.scene_margin ||
               p.y() < bounds.min.y() - lim.scene_margin || p.y() > bounds.max.y() + lim.scene_margin;
    };
    auto clamped = [&](const Eigen::Vector2d& p) {
        return Eigen::Vector2d(std::clamp(p.x(), bounds.min.x(), bounds.max.x()),
                               std::clamp(p.y(), bounds.min.y(), bounds.max.y()));
    };
    auto spans = [&] {
        return fmt::format("scene '{}' spans x {:.2f} … {:.2f}, y {:.2f} … {:.2f} m", s.id, bounds.min.x(),
                           bounds.max.x(), bounds.min.y(), bounds.max.y());
    };
    {
        const Eigen::Vector2d p(r.character().start().x(), r.character().start().y());
        if (outside(p)) {
            const Eigen::Vector2d on = s.navmeshes.loose.closest_point(clamped(p)).point;
            return bad(
                fmt::format("the start ({:.4g}, {:.4g}) is not on the walkable floor: it is outside the "
                            "scene ({}); the closest walkable point is ({:.2f}, {:.2f})",
                            p.x(), p.y(), spans(), on.x(), on.y()));
        }
    }
    const Eigen::Vector2d start(r.character().start().x(), r.character().start().y());
    const geometry::MeshPoint on = s.navmeshes.loose.closest_point(start);
    if ((on.point - start).norm() > lim.max_start_snap) {
        return bad(fmt::format(
            "the start ({:.2f}, {:.2f}) is not on the walkable floor of '{}'; the closest walkable point "
            "is ({:.2f}, {:.2f})",
            start.x(), start.y(), s.id, on.point.x(), on.point.y()));
    }
    geometry::PathQuery query(s.navmeshes.loose);
    Eigen::Vector2d at = start;
    for (std::size_t i = 0; i < r.tasks().size(); ++i) {
        const msg::Task& t = r.tasks()[i];
        const std::string where = fmt::format("task {} ({})", i, dds::task_name(t.kind()));
        if (!t.object_id().empty()) {
            const geometry::SceneObject* o = s.find(t.object_id());
            if (o == nullptr) {
                return Rejection{msg::UNKNOWN_OBJECT,
                                 fmt::format("{}: no object '{}' in scene '{}' (objects: {})", where,
                                             t.object_id(), s.id, object_list(s.scene)),
                                 std::nullopt};
            }
            const auto aff = s.affordances(*o);
            const char* need = t.kind() == msg::SIT_ON ? "sit" : t.kind() == msg::LIE_ON ? "lie" : nullptr;
            if (need != nullptr && std::find(aff.begin(), aff.end(), need) == aff.end()) {
                std::string why = o->interactable ? "" : " (it is not marked interactable in the scene)";
                if (const auto f = s.found.find(o->id); f != s.found.end()) {
                    why = "; " + (t.kind() == msg::SIT_ON ? f->second.sit_reason : f->second.lie_reason);
                }
                return Rejection{msg::NOT_AFFORDED,
                                 fmt::format("{}: '{}' ({}) cannot be {} on{}", where, o->id,
                                             geometry::to_string(o->category),
                                             t.kind() == msg::SIT_ON ? "sat" : "lain", why),
                                 std::nullopt};
            }
        }
        // Sitting or lying down starts with a walk to the object when it is out of reach.
        if (t.kind() == msg::WALK_TO || t.kind() == msg::SIT_ON || t.kind() == msg::LIE_ON) {
            const Eigen::Vector2d goal = t.object_id().empty() ? Eigen::Vector2d(t.point().x(), t.point().y())
                                                               : s.approach(*s.find(t.object_id()));
            if (outside(goal)) {
                const geometry::Navmesh& nav = s.navmeshes.loose;
                const geometry::MeshPoint from = nav.closest_point(at);
                const int component =
                    from.triangle >= 0 ? nav.components()[static_cast<std::size_t>(from.triangle)] : -1;
                const Eigen::Vector2d closest = nav.closest_point(clamped(goal), component).point;
                return Rejection{msg::UNREACHABLE,
                                 fmt::format("{}: the point ({:.4g}, {:.4g}) is outside the scene ({}); the "
                                             "closest reachable point is ({:.2f}, {:.2f})",
                                             where, goal.x(), goal.y(), spans(), closest.x(), closest.y()),
                                 closest};
            }
            const geometry::PathResult p = query.find(at, goal);
            if (p.status == geometry::PathStatus::unreachable) {
                return Rejection{msg::UNREACHABLE, fmt::format("{}: {}", where, p.message),
                                 p.closest_reachable};
            }
            if (!p.found()) {
                // Far off the floor: the closest point the body can walk to, in the start's part of it.
                const geometry::Navmesh& nav = s.navmeshes.loose;
                const geometry::MeshPoint from = nav.closest_point(at);
                const int component =
                    from.triangle >= 0 ? nav.components()[static_cast<std::size_t>(from.triangle)] : -1;
                const Eigen::Vector2d closest = nav.closest_point(goal, component).point;
                return Rejection{msg::UNREACHABLE,
                                 fmt::format("{}: {}; the closest reachable point is ({:.2f}, {:.2f})", where,
                                             p.message, closest.x(), closest.y()),
                                 closest};
            }
            at = p.goal;
        }
    }
    return std::nullopt;
}

msg::Status failed_status(const msg::SynthesisRequest& r, const Rejection& why)
{
    msg::Status s;
    s.api_version(msg::CURRENT_API);
    s.request_id(r.request_id());
    s.client_id(r.client_id());
    s.state(msg::FAILED);
    s.error(why.code);
    s.message(why.message);
    if (why.closest_reachable) {
        s.closest_reachable().x(why.closest_reachable->x());
        s.closest_reachable().y(why.closest_reachable->y());
    }
    return s;
}

} // namespace inhabit::server
