#include <inhabit/motion/foot_lock.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace inhabit::motion {

namespace {

double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b)
{
    return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0));
}

// Two-bone IK (after D. Holden's "simple two joint IK"): rotates hip and knee so the ankle reaches
// `target` as closely as the leg allows; the ankle's world rotation is kept.
void solve_leg(const Skeleton& s, Pose& pose, int hip, int knee, int ankle, const Eigen::Vector3d& target)
{
    const JointTransforms j = forward_kinematics(s, pose);
    const auto h = static_cast<std::size_t>(hip), k = static_cast<std::size_t>(knee),
               an = static_cast<std::size_t>(ankle);
    const Eigen::Vector3d a = j.position[h], b = j.position[k], c = j.position[an];
    const double lab = (b - a).norm(), lcb = (c - b).norm();
    const double lat = std::clamp((target - a).norm(), 0.01, lab + lcb - 1e-4);
    const double ac_ab_0 = angle_between(c - a, b - a), ba_bc_0 = angle_between(a - b, c - b);
    const double ac_at_0 = angle_between(c - a, target - a);
    const double ac_ab_1 =
        std::acos(std::clamp((lcb * lcb - lab * lab - lat * lat) / (-2.0 * lab * lat), -1.0, 1.0));
    const double ba_bc_1 =
        std::acos(std::clamp((lat * lat - lab * lab - lcb * lcb) / (-2.0 * lab * lcb), -1.0, 1.0));
    Eigen::Vector3d axis0 = (c - a).cross(b - a);
    if (axis0.norm() < 1e-9) { // a straight leg: bend about the hip's lateral axis
        axis0 = j.rotation[h] * Eigen::Vector3d::UnitX();
    }
    axis0.normalize();
    Eigen::Vector3d axis1 = (c - a).cross(target - a);
    const Eigen::Quaterniond r0(Eigen::AngleAxisd(ac_ab_1 - ac_ab_0, axis0));
    const Eigen::Quaterniond r1(Eigen::AngleAxisd(ba_bc_1 - ba_bc_0, axis0));
    const Eigen::Quaterniond r2 = axis1.norm() > 1e-9
                                      ? Eigen::Quaterniond(Eigen::AngleAxisd(ac_at_0, axis1.normalized()))
                                      : Eigen::Quaterniond::Identity();
    const Eigen::Quaterniond a_gr(j.rotation[h]), b_gr(j.rotation[k]), c_gr(j.rotation[an]);
    pose.local[h] = (pose.local[h] * (a_gr.conjugate() * (r2 * r0) * a_gr)).normalized();
    pose.local[k] = (pose.local[k] * (b_gr.conjugate() * r1 * b_gr)).normalized();
    // Keep the ankle's world rotation: its new local = (new knee world)⁻¹ · old ankle world.
    const JointTransforms after = forward_kinematics(s, pose);
    pose.local[an] = (Eigen::Quaterniond(after.rotation[k]).conjugate() * c_gr).normalized();
}

} // namespace

Motion lock_feet(const Skeleton& s, const Motion& m, const FootLockOptions& o, FootLockReport* report)
{
    Motion out = m;
    const std::size_t n = m.frames.size();
    if (n < 3) {
        return out;
    }
    std::vector<JointTransforms> fk(n);
    for (std::size_t t = 0; t < n; ++t) {
        fk[t] = forward_kinematics(s, m.frames[t]);
    }
    const double dt = 1.0 / m.fps;
    struct Leg {
        Joint hip, knee, ankle, foot;
    };
    const Leg legs[2] = {{Joint::left_hip, Joint::left_knee, Joint::left_ankle, Joint::left_foot},
                         {Joint::right_hip, Joint::right_knee, Joint::right_ankle, Joint::right_foot}};
    FootLockReport rep;
    for (int side = 0; side < 2; ++side) {
        const Leg& leg = legs[side];
        const auto ankle = static_cast<std::size_t>(index(leg.ankle)),
                   foot = static_cast<std::size_t>(index(leg.foot));
        const double low = s.rest[foot].z() + o.height;
        std::vector<bool> planted(n, false);
        for (std::size_t t = 0; t < n; ++t) {
            const std::size_t a = t == 0 ? 0 : t - 1, b = std::min(n - 1, t + 1);
            const double v = (fk[b].position[ankle] - fk[a].position[ankle]).head<2>().norm() /
                             (static_cast<double>(b - a) * dt);
            planted[t] = fk[t].position[foot].z() < low && v < o.speed;
        }
        Eigen::Vector3d lock = Eigen::Vector3d::Zero(), released = Eigen::Vector3d::Zero();
        int since_release = o.blend_frames + 1;
        for (std::size_t t = 0; t < n; ++t) {
            const Eigen::Vector3d original = fk[t].position[ankle];
            Eigen::Vector3d target = original;
            if (planted[t]) {
                if (t == 0 || !planted[t - 1]) {
                    // A new contact starts where the foot is (or where the blend has it now).
                    lock = since_release <= o.blend_frames
                               ? Eigen::Vector3d(released +
                                                 (original - released) * (static_cast<double>(since_release) /
                                                                          (o.blend_frames + 1)))
                               : original;
                }
                target = lock;
                ++rep.locked_frames[side];
                since_release = 0;
                released = target;
            } else if (++since_release <= o.blend_frames) {
                const double w = static_cast<double>(since_release) / (o.blend_frames + 1);
                target = released + (original - released) * w;
            }
            if ((target - original).norm() > 1e-6) {
                solve_leg(s, out.frames[t], index(leg.hip), index(leg.knee), index(leg.ankle), target);
                rep.max_correction = std::max(rep.max_correction, (target - original).norm());
            }
        }
    }
    if (report != nullptr) {
        *report = rep;
    }
    return out;
}

} // namespace inhabit::motion
