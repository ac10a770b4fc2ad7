#include <inhabit/motion/error.hpp>
#include <inhabit/motion/retarget.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <deque>

namespace inhabit::motion {

namespace {

RetargetMap make_map(std::string name, BvhAxes axes, bool rest_frame,
                     std::initializer_list<std::pair<Joint, JointSource>> entries)
{
    RetargetMap m;
    m.name = std::move(name);
    m.axes = axes;
    m.first_frame_is_rest = rest_frame;
    for (const auto& [j, s] : entries) {
        m.joints[static_cast<std::size_t>(index(j))] = s;
    }
    return m;
}

// The canonical bone whose direction each joint's rotation is solved for (−1: keep the file's rotation).
constexpr std::array<int, kNumJoints> aim_child = {
    -1 /*pelvis: hip axis*/, 4, 5, 6, 7, 8, 9, 10, 11, 12, -1, -1, 15, 16, 17, -1, 18, 19, 20, 21, -1, -1};

Eigen::Matrix3d min_rotation(const Eigen::Vector3d& from, const Eigen::Vector3d& to)
{
    return Eigen::Quaterniond::FromTwoVectors(from, to).toRotationMatrix();
}

} // namespace

const RetargetMap& daz_map()
{
    static const RetargetMap m = make_map(
        "cgspeed-daz", BvhAxes{BvhAxes::Up::y, 0.01}, true,
        {{Joint::pelvis, {"hip"}},
         {Joint::left_hip, {"lThigh"}},
         {Joint::right_hip, {"rThigh"}},
         {Joint::spine1, {"abdomen"}},
         {Joint::left_knee, {"lShin"}},
         {Joint::right_knee, {"rShin"}},
         {Joint::spine2, {"chest"}},
         {Joint::left_ankle, {"lFoot"}},
         {Joint::right_ankle, {"rFoot"}},
         {Joint::spine3, {"chest", "neck", 0.45}},
         {Joint::left_foot, {"lFoot", "", 0.75, true}},
         {Joint::right_foot, {"rFoot", "", 0.75, true}},
         {Joint::neck, {"neck"}},
         {Joint::left_collar, {"lCollar"}},
         {Joint::right_collar, {"rCollar"}},
         {Joint::head, {"head"}},
         {Joint::left_shoulder, {"lShldr"}},
         {Joint::right_shoulder, {"rShldr"}},
         {Joint::left_elbow, {"lForeArm"}},
         {Joint::right_elbow, {"rForeArm"}},
         {Joint::left_wrist, {"lHand"}},
         {Joint::right_wrist, {"rHand"}}});
    return m;
}

const RetargetMap& max_map()
{
    static const RetargetMap m = make_map(
        "cgspeed-3dsmax", BvhAxes{BvhAxes::Up::y, 0.0564444}, false,
        {{Joint::pelvis, {"Hips"}},
         {Joint::left_hip, {"LeftHip"}},
         {Joint::right_hip, {"RightHip"}},
         {Joint::spine1, {"Chest"}}, // 'lowerback' sits on the hips; 'lowerneck' on 'Chest2'

         {Joint::left_knee, {"LeftKnee"}},
         {Joint::right_knee, {"RightKnee"}},
         {Joint::spine2, {"Chest", "Chest2", 0.5}},
         {Joint::left_ankle, {"LeftAnkle"}},
         {Joint::right_ankle, {"RightAnkle"}},
         {Joint::spine3, {"Chest", "Chest2", 0.85}},
         {Joint::left_foot, {"LeftToe"}},
         {Joint::right_foot, {"RightToe"}},
         {Joint::neck, {"lowerneck"}},
         {Joint::left_collar, {"LeftCollar"}},
         {Joint::right_collar, {"RightCollar"}},
         {Joint::head, {"Head"}},
         {Joint::left_shoulder, {"LeftShoulder"}},
         {Joint::right_shoulder, {"RightShoulder"}},
         {Joint::left_elbow, {"LeftElbow"}},
         {Joint::right_elbow, {"RightElbow"}},
         {Joint::left_wrist, {"LeftWrist"}},
         {Joint::right_wrist, {"RightWrist"}}});
    return m;
}

const RetargetMap& mb_map()
{
    static const RetargetMap m = make_map(
        "cmu-31", BvhAxes{BvhAxes::Up::y, 0.0564444}, false,
        {{Joint::pelvis, {"Hips"}},
         {Joint::left_hip, {"LeftUpLeg"}},
         {Joint::right_hip, {"RightUpLeg"}},
         {Joint::spine1, {"Spine"}}, // 'LowerBack' sits on the hips; 'Neck' on 'Spine1'

         {Joint::left_knee, {"LeftLeg"}},
         {Joint::right_knee, {"RightLeg"}},
         {Joint::spine2, {"Spine", "Spine1", 0.5}},
         {Joint::left_ankle, {"LeftFoot"}},
         {Joint::right_ankle, {"RightFoot"}},
         {Joint::spine3, {"Spine", "Spine1", 0.85}},
         {Joint::left_foot, {"LeftToeBase"}},
         {Joint::right_foot, {"RightToeBase"}},
         {Joint::neck, {"Neck"}},
         {Joint::left_collar, {"LeftShoulder"}},
         {Joint::right_collar, {"RightShoulder"}},
         {Joint::head, {"Head"}},
         {Joint::left_shoulder, {"LeftArm"}},
         {Joint::right_shoulder, {"RightArm"}},
         {Joint::left_elbow, {"LeftForeArm"}},
         {Joint::right_elbow, {"RightForeArm"}},
         {Joint::left_wrist, {"LeftHand"}},
         {Joint::right_wrist, {"RightHand"}}});
    return m;
}

const RetargetMap& inhabit_map()
{
    static const RetargetMap m = [] {
        RetargetMap r;
        r.name = "inhabit";
        r.axes = BvhAxes{};
        for (int j = 0; j < kNumJoints; ++j) {
            r.joints[static_cast<std::size_t>(j)] = JointSource(std::string(joint_name(j)));
        }
        return r;
    }();
    return m;
}

const RetargetMap* detect_map(const BvhClip& clip)
{
    for (const RetargetMap* m : {&inhabit_map(), &daz_map(), &max_map(), &mb_map()}) {
        const bool all = std::all_of(m->joints.begin(), m->joints.end(), [&](const JointSource& s) {
            return clip.find(s.a) >= 0 && (s.b.empty() || clip.find(s.b) >= 0);
        });
        if (all) {
            return m;
        }
    }
    return nullptr;
}

RetargetResult retarget(const BvhClip& clip, const RetargetMap& map, const BodyModel& body,
                        const RetargetOptions& options, std::string_view what)
{
    struct Source {
        int a = -1, b = -1;
        double t = 0.0;
        bool end_site = false;
    };
    std::array<Source, kNumJoints> src;
    for (int j = 0; j < kNumJoints; ++j) {
        const JointSource& s = map.joints[static_cast<std::size_t>(j)];
        Source& o = src[static_cast<std::size_t>(j)];
        o.a = clip.find(s.a);
        o.b = s.b.empty() ? -1 : clip.find(s.b);
        o.t = s.t;
        o.end_site = s.end_site;
        if (o.a < 0 || (!s.b.empty() && o.b < 0)) {
            throw MotionError(fmt::format("{}: joint '{}' of the {} mapping is not in the file", what,
                                          o.a < 0 ? s.a : s.b, map.name));
        }
        if (o.end_site && !clip.joints[static_cast<std::size_t>(o.a)].has_end_site) {
            throw MotionError(fmt::format("{}: joint '{}' has no End Site", what, s.a));
        }
    }
    const int first = map.first_frame_is_rest ? 1 : 0;
    if (clip.num_frames() - first < 2) {
        throw MotionError(fmt::format("{}: {} frame(s) of motion is too short", what, clip.num_frames() - first));
    }
    const Eigen::Matrix3d c = map.axes.basis();
    const Skeleton& sk = body.skeleton();
    const auto& parents = joint_parents();

    auto targets = [&](const BvhPose& p) {
        std::array<Eigen::Vector3d, kNumJoints> t;
        for (std::size_t j = 0; j < kNumJoints; ++j) {
            const Source& s = src[j];
            const Eigen::Vector3d pa = p.position[static_cast<std::size_t>(s.a)];
            const Eigen::Vector3d pb = s.end_site ? p.end_site[static_cast<std::size_t>(s.a)]
                                       : s.b >= 0 ? p.position[static_cast<std::size_t>(s.b)]
                                                  : pa;
            t[j] = c * ((1 - s.t) * pa + s.t * pb);
        }
        return t;
    };

    // The file's rest pose (every channel zero) fixes the constant difference between its bones
    // and ours, and the leg length that scales its root motion.
    BvhClip rest_clip = clip;
    rest_clip.frames = Eigen::MatrixXd::Zero(1, clip.num_channels());
    const BvhPose rest_pose = bvh_forward_kinematics(rest_clip, 0);
    const auto rest_t = targets(rest_pose);
    std::array<Eigen::Matrix3d, kNumJoints> correction;
    auto aim = [&](std::size_t j, const std::array<Eigen::Vector3d, kNumJoints>& pos) -> Eigen::Vector3d {
        if (j == 0) {
            return pos[static_cast<std::size_t>(index(Joint::right_hip))] - pos[static_cast<std::size_t>(index(Joint::left_hip))];
        }
        return pos[static_cast<std::size_t>(aim_child[j])] - pos[j];
    };
    for (std::size_t j = 0; j < kNumJoints; ++j) {
        if (j != 0 && aim_child[j] < 0) {
            correction[j] = Eigen::Matrix3d::Identity();
            continue;
        }
        const Eigen::Vector3d ours = aim(j, sk.rest);
        const Eigen::Vector3d theirs = aim(j, rest_t);
        if (theirs.norm() < 1e-9) {
            throw MotionError(fmt::format("{}: the {} mapping gives '{}' a zero-length bone", what, map.name, joint_name(static_cast<int>(j))));
        }
        correction[j] = min_rotation(ours.normalized(), theirs.normalized());
    }
    double rest_low = INFINITY;
    for (const auto& p : rest_pose.position) {
        rest_low = std::min(rest_low, (c * p).z());
    }
    for (std::size_t j = 0; j < rest_pose.end_site.size(); ++j) {
        if (clip.joints[j].has_end_site) {
            rest_low = std::min(rest_low, (c * rest_pose.end_site[j]).z());
        }
    }
    const double file_leg = rest_t[0].z() - rest_low;
    if (!(file_leg > 0.0)) {
        throw MotionError(fmt::format("{}: the rest pose's pelvis is not above its feet", what));
    }
    RetargetResult out;
    out.scale = sk.pelvis_height() / file_leg;
    out.motion.fps = clip.fps();

    Eigen::Vector3d previous_root = Eigen::Vector3d::Zero();
    for (int f = first; f < clip.num_frames(); ++f) {
        const BvhPose p = bvh_forward_kinematics(clip, f);
        const auto t = targets(p);
        std::array<Eigen::Matrix3d, kNumJoints> global;
        for (std::size_t j = 0; j < kNumJoints; ++j) {
            // Rotation transfer (keeps the twist), then the smallest turn that points the bone
            // where the file's joints are.
            const Eigen::Matrix3d transfer = c * p.rotation[static_cast<std::size_t>(src[j].a)] * c.transpose() * correction[j];
            if (j != 0 && aim_child[j] < 0) {
                global[j] = transfer;
                continue;
            }
            const Eigen::Vector3d want = aim(j, t);
            const Eigen::Vector3d have = transfer * aim(j, sk.rest);
            global[j] = want.norm() > 1e-9 ? Eigen::Matrix3d(min_rotation(have.normalized(), want.normalized()) * transfer)
                                           : transfer;
        }
        Pose pose;
        pose.root = t[0] * out.scale;
        for (std::size_t j = 0; j < kNumJoints; ++j) {
            const int par = parents[j];
            const Eigen::Matrix3d local = par < 0 ? global[j] : Eigen::Matrix3d(global[static_cast<std::size_t>(par)].transpose() * global[j]);
            pose.local[j] = Eigen::Quaterniond(local).normalized();
        }
        if (f > first) {
            const double jump = (pose.root - previous_root).norm();
            if (jump * clip.fps() > options.max_root_speed) {
                throw MotionError(fmt::format("{}: the root jumps {:.2f} m between frames {} and {} (a capture glitch)",
                                              what, jump, f - 1, f));
            }
        }
        previous_root = pose.root;
        out.motion.frames.push_back(pose);
    }

    // Feet on the floor: the lowest skin point of each frame, its minimum over a sliding window
    // (so jumps and steps keep their lift), smoothed, becomes the floor.
    const std::size_t n = out.motion.frames.size();
    std::vector<double> low(n);
    for (std::size_t f = 0; f < n; ++f) {
        low[f] = body.vertices(body.joints(out.motion.frames[f])).row(2).minCoeff();
    }
    const auto half = static_cast<std::ptrdiff_t>(std::max(1.0, 0.5 * options.floor_window * clip.fps()));
    std::vector<double> floor_min(n), shift(n);
    // Frames [lo, hi] of the window centred on f, cut at the clip's ends.
    const auto window = [&](std::size_t f) {
        const auto lo = static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, static_cast<std::ptrdiff_t>(f) - half));
        const auto hi = static_cast<std::size_t>(std::min<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(n) - 1, static_cast<std::ptrdiff_t>(f) + half));
        return std::pair{lo, hi};
    };
    for (std::size_t f = 0; f < n; ++f) {
        const auto [lo, hi] = window(f);
        floor_min[f] = *std::min_element(low.begin() + static_cast<std::ptrdiff_t>(lo), low.begin() + static_cast<std::ptrdiff_t>(hi) + 1);
    }
    double total = 0.0;
    for (std::size_t f = 0; f < n; ++f) {
        const auto [lo, hi] = window(f);
        double sum = 0.0;
        for (std::size_t k = lo; k <= hi; ++k) {
            sum += floor_min[k];
        }
        // Never leave a frame below the floor: the smoothed floor is capped by the frame's own low point.
        shift[f] = std::min(sum / static_cast<double>(hi - lo + 1), low[f]);
        out.motion.frames[f].root.z() -= shift[f];
        total += shift[f];
    }
    out.mean_floor_shift = total / static_cast<double>(n);
    return out;
}

double foot_contact_score(const Skeleton& skeleton, const Motion& motion)
{
    const std::size_t n = motion.frames.size();
    if (n < 3) {
        return 0.0;
    }
    const std::array<int, 4> feet = {index(Joint::left_ankle), index(Joint::left_foot), index(Joint::right_ankle),
                                     index(Joint::right_foot)};
    std::vector<JointTransforms> j(n);
    for (std::size_t f = 0; f < n; ++f) {
        j[f] = forward_kinematics(skeleton, motion.frames[f]);
    }
    double score = 0.0;
    for (std::size_t f = 1; f + 1 < n; ++f) {
        double speed = INFINITY, height = INFINITY;
        for (const int k : feet) {
            const auto ku = static_cast<std::size_t>(k);
            speed = std::min(speed, (j[f + 1].position[ku] - j[f - 1].position[ku]).norm() * motion.fps / 2.0);
            height = std::min(height, j[f].position[ku].z());
        }
        score += std::exp(-std::max(speed - 0.075, 0.0)) * std::exp(-std::max(std::abs(height) - 0.05, 0.0));
    }
    return score / static_cast<double>(n - 2);
}

} // namespace inhabit::motion
