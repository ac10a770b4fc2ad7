#include <inhabit/motion/error.hpp>
#include <inhabit/motion/skeleton.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace inhabit::motion {

namespace {
constexpr std::array<std::string_view, kNumJoints> names = {
    "pelvis",     "left_hip",    "right_hip",      "spine1",         "left_knee",  "right_knee",
    "spine2",     "left_ankle",  "right_ankle",    "spine3",         "left_foot",  "right_foot",
    "neck",       "left_collar", "right_collar",   "head",           "left_shoulder", "right_shoulder",
    "left_elbow", "right_elbow", "left_wrist",     "right_wrist"};
constexpr std::array<int, kNumJoints> parents = {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19};
} // namespace

std::string_view joint_name(int joint)
{
    return joint >= 0 && joint < kNumJoints ? names[static_cast<std::size_t>(joint)] : std::string_view("?");
}

const std::array<int, kNumJoints>& joint_parents() { return parents; }

int mirror_joint(int joint)
{
    const std::string_view n = joint_name(joint);
    for (int j = 0; j < kNumJoints; ++j) {
        const std::string_view m = names[static_cast<std::size_t>(j)];
        if ((n.starts_with("left_") && m.starts_with("right_") && n.substr(5) == m.substr(6)) ||
            (n.starts_with("right_") && m.starts_with("left_") && n.substr(6) == m.substr(5))) {
            return j;
        }
    }
    return joint;
}

void validate(const BodyShape& s)
{
    if (!std::isfinite(s.height) || s.height < 1.4 || s.height > 2.1) {
        throw MotionError(fmt::format("body shape: height {} m is outside [1.40, 2.10]", s.height));
    }
    if (!std::isfinite(s.build) || s.build < -1.0 || s.build > 1.0) {
        throw MotionError(fmt::format("body shape: build {} is outside [-1, 1]", s.build));
    }
}

Skeleton Skeleton::from_shape(const BodyShape& shape)
{
    validate(shape);
    Skeleton s;
    s.shape = shape;
    const double H = shape.height;
    const double hip = 0.052 * (1.0 + 0.08 * shape.build); // half hip-joint spacing / H
    // Anthropometric proportions of stature (after Drillis & Contini), T-pose, facing +y, right +x.
    auto set = [&](Joint j, double x, double y, double z) { s.rest[static_cast<std::size_t>(j)] = H * Eigen::Vector3d(x, y, z); };
    set(Joint::pelvis, 0.0, 0.0, 0.545);
    set(Joint::left_hip, -hip, 0.0, 0.51);
    set(Joint::right_hip, hip, 0.0, 0.51);
    set(Joint::left_knee, -0.05, 0.005, 0.285);
    set(Joint::right_knee, 0.05, 0.005, 0.285);
    set(Joint::left_ankle, -0.05, -0.01, 0.045);
    set(Joint::right_ankle, 0.05, -0.01, 0.045);
    set(Joint::left_foot, -0.055, 0.075, 0.012);
    set(Joint::right_foot, 0.055, 0.075, 0.012);
    set(Joint::spine1, 0.0, -0.005, 0.61);
    set(Joint::spine2, 0.0, -0.005, 0.675);
    set(Joint::spine3, 0.0, -0.005, 0.74);
    set(Joint::neck, 0.0, -0.01, 0.835);
    set(Joint::head, 0.0, 0.0, 0.875);
    set(Joint::left_collar, -0.03, -0.005, 0.80);
    set(Joint::right_collar, 0.03, -0.005, 0.80);
    set(Joint::left_shoulder, -0.105, -0.01, 0.815);
    set(Joint::right_shoulder, 0.105, -0.01, 0.815);
    set(Joint::left_elbow, -0.291, -0.01, 0.815);
    set(Joint::right_elbow, 0.291, -0.01, 0.815);
    set(Joint::left_wrist, -0.437, -0.01, 0.815);
    set(Joint::right_wrist, 0.437, -0.01, 0.815);
    for (int j = 0; j < kNumJoints; ++j) {
        const int p = parents[static_cast<std::size_t>(j)];
        s.offset[static_cast<std::size_t>(j)] =
            p < 0 ? s.rest[0] : Eigen::Vector3d(s.rest[static_cast<std::size_t>(j)] - s.rest[static_cast<std::size_t>(p)]);
    }
    return s;
}

Pose Pose::rest(const Skeleton& s, double x, double y)
{
    Pose p;
    p.root = Eigen::Vector3d(x, y, s.pelvis_height());
    return p;
}

JointTransforms forward_kinematics(const Skeleton& s, const Pose& pose)
{
    JointTransforms t;
    for (int j = 0; j < kNumJoints; ++j) {
        const auto ju = static_cast<std::size_t>(j);
        const Eigen::Matrix3d local = pose.local[ju].normalized().toRotationMatrix();
        const int p = parents[ju];
        if (p < 0) {
            t.rotation[ju] = local;
            t.position[ju] = pose.root;
        } else {
            const auto pu = static_cast<std::size_t>(p);
            t.rotation[ju] = t.rotation[pu] * local;
            t.position[ju] = t.position[pu] + t.rotation[pu] * s.offset[ju];
        }
    }
    return t;
}

Pose mirror(const Pose& p)
{
    Pose out;
    out.root = Eigen::Vector3d(-p.root.x(), p.root.y(), p.root.z());
    for (int j = 0; j < kNumJoints; ++j) {
        // M·R·M with M = diag(−1, 1, 1): the quaternion (w, x, y, z) becomes (w, x, −y, −z).
        const Eigen::Quaterniond& q = p.local[static_cast<std::size_t>(mirror_joint(j))];
        out.local[static_cast<std::size_t>(j)] = Eigen::Quaterniond(q.w(), q.x(), -q.y(), -q.z());
    }
    return out;
}

Motion mirror(const Motion& m)
{
    Motion out;
    out.fps = m.fps;
    out.frames.reserve(m.frames.size());
    for (const Pose& p : m.frames) {
        out.frames.push_back(mirror(p));
    }
    return out;
}

Motion resample(const Motion& m, double fps)
{
    if (!(fps > 0.0) || !(m.fps > 0.0)) {
        throw MotionError(fmt::format("resample: frame rates must be positive (from {} to {})", m.fps, fps));
    }
    Motion out;
    out.fps = fps;
    if (m.frames.empty()) {
        return out;
    }
    const double duration = m.duration();
    const auto n = static_cast<std::size_t>(std::floor(duration * fps + 1e-9)) + 1;
    out.frames.reserve(n);
    for (std::size_t k = 0; k < n; ++k) {
        const double src = static_cast<double>(k) / fps * m.fps;
        const auto i0 = std::min(static_cast<std::size_t>(std::floor(src)), m.frames.size() - 1);
        const std::size_t i1 = std::min(i0 + 1, m.frames.size() - 1);
        const double t = std::clamp(src - static_cast<double>(i0), 0.0, 1.0);
        Pose p;
        p.root = (1 - t) * m.frames[i0].root + t * m.frames[i1].root;
        for (std::size_t j = 0; j < kNumJoints; ++j) {
            p.local[j] = m.frames[i0].local[j].slerp(t, m.frames[i1].local[j]);
        }
        out.frames.push_back(p);
    }
    return out;
}

Rot6 to_6d(const Eigen::Matrix3d& r)
{
    Rot6 v;
    v << r.col(0), r.col(1);
    return v;
}

Eigen::Matrix3d from_6d(const Rot6& v)
{
    Eigen::Vector3d a = v.head<3>();
    Eigen::Vector3d b = v.tail<3>();
    if (a.norm() < 1e-12) {
        a = Eigen::Vector3d::UnitX();
    }
    const Eigen::Vector3d x = a.normalized();
    Eigen::Vector3d y = b - x.dot(b) * x;
    if (y.norm() < 1e-12) { // b parallel to a: any perpendicular
        y = x.unitOrthogonal();
    }
    y.normalize();
    Eigen::Matrix3d r;
    r << x, y, x.cross(y);
    return r;
}

Eigen::Matrix<double, kPoseFeatures, 1> pose_to_features(const Pose& pose)
{
    Eigen::Matrix<double, kPoseFeatures, 1> f;
    f.head<3>() = pose.root;
    for (int j = 0; j < kNumJoints; ++j) {
        f.segment<6>(3 + 6 * j) = to_6d(pose.local[static_cast<std::size_t>(j)].normalized().toRotationMatrix());
    }
    return f;
}

Pose pose_from_features(const Eigen::Ref<const Eigen::VectorXd>& f)
{
    if (f.size() != kPoseFeatures) {
        throw MotionError(fmt::format("pose features: {} numbers, expected {}", f.size(), kPoseFeatures));
    }
    if (!f.allFinite()) {
        throw MotionError("pose features: NaN or infinite values");
    }
    Pose p;
    p.root = f.head<3>();
    for (int j = 0; j < kNumJoints; ++j) {
        p.local[static_cast<std::size_t>(j)] = Eigen::Quaterniond(from_6d(f.segment<6>(3 + 6 * j)));
    }
    return p;
}

BodyFrame BodyFrame::from_joints(const Eigen::Vector3d& pelvis, const Eigen::Vector3d& left_hip,
                                 const Eigen::Vector3d& right_hip)
{
    Eigen::Vector3d x = right_hip - left_hip;
    x.z() = 0.0;
    if (x.norm() < 1e-9) {
        throw MotionError("body frame: the hips are vertically aligned (no left-right direction)");
    }
    x.normalize();
    const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
    BodyFrame f;
    f.rotation << x, z.cross(x), z;
    f.origin = pelvis;
    return f;
}

BodyFrame BodyFrame::from_joints(const JointTransforms& j)
{
    return from_joints(j.position[index(Joint::pelvis)], j.position[index(Joint::left_hip)],
                       j.position[index(Joint::right_hip)]);
}

Pose BodyFrame::to_local(const Pose& world) const
{
    Pose p = world;
    p.root = to_local(world.root);
    p.local[0] = Eigen::Quaterniond(rotation.transpose() * world.local[0].normalized().toRotationMatrix());
    return p;
}

Pose BodyFrame::to_world(const Pose& local) const
{
    Pose p = local;
    p.root = to_world(local.root);
    p.local[0] = Eigen::Quaterniond(rotation * local.local[0].normalized().toRotationMatrix());
    return p;
}

BodyFrame BodyFrame::compose(const BodyFrame& inner) const
{
    BodyFrame f;
    f.rotation = rotation * inner.rotation;
    f.origin = rotation * inner.origin + origin;
    return f;
}

} // namespace inhabit::motion
