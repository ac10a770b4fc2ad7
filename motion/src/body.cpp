#include <inhabit/motion/body.hpp>
#include <inhabit/motion/error.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace inhabit::motion {

namespace {

constexpr std::array<std::string_view, kNumMarkers> marker_names = {
    "C7",      "CLAV",    "LANK",  "LFWT",   "LBAK",   "LBCEP", "LBSH",     "LBUM",  "LBUST", "LCHEECK",
    "LELB",    "LELBIN",  "LFIN",  "LFRM2",  "LFTHI",  "LFTHIIN", "LHEE",   "LIWR",  "LKNE",  "LKNI",
    "LMT1",    "LMT5",    "LNWST", "LOWR",   "LBWT",   "LRSTBEEF", "LSHO",  "LTHI",  "LTHMB", "LTIB",
    "LTOE",    "MBLLY",   "RANK",  "RFWT",   "RBAK",   "RBCEP", "RBSH",     "RBUM",  "RBUSTLO", "RCHEECK",
    "RELB",    "RELBIN",  "RFIN",  "RFRM2",  "RFRM2IN", "RFTHI", "RFTHIIN", "RHEE",  "RKNE",  "RKNI",
    "RMT1",    "RMT5",    "RNWST", "ROWR",   "RBWT",   "RRSTBEEF", "RSHO",  "RTHI",  "RTHMB", "RTIB",
    "RTOE",    "STRN",    "T8",    "LFHD",   "LBHD",   "RFHD",  "RBHD"};

// Body segments: a tapered elliptical capsule from a to b, moved by `joint`, blending at its ends
// with the parent (a end) and `child` (b end). `width` lies along `side` (projected off the axis).
enum Seg {
    pelvis_seg, abdomen, chest, neck_seg, head_seg, l_collar, r_collar, l_upper_arm, r_upper_arm, l_forearm,
    r_forearm, l_hand, r_hand, l_thigh, r_thigh, l_shin, r_shin, l_foot_seg, r_foot_seg, num_segs
};
struct Segment {
    Eigen::Vector3d a, b;
    double width_a, depth_a, width_b, depth_b;
    Eigen::Vector3d side;
    int joint;
    int child; // −1: none
    bool blend_a = true;
};

Seg mirror_seg(Seg s)
{
    switch (s) {
    case l_collar: return r_collar;
    case l_upper_arm: return r_upper_arm;
    case l_forearm: return r_forearm;
    case l_hand: return r_hand;
    case l_thigh: return r_thigh;
    case l_shin: return r_shin;
    case l_foot_seg: return r_foot_seg;
    default: return s;
    }
}

std::array<Segment, num_segs> segments_of(const Skeleton& s)
{
    const double H = s.shape.height;
    const double f = 1.0 + 0.25 * s.shape.build;
    auto at = [&](Joint j) { return s.rest[static_cast<std::size_t>(index(j))]; };
    const Eigen::Vector3d up = Eigen::Vector3d::UnitZ(), fwd = Eigen::Vector3d::UnitY(), right = Eigen::Vector3d::UnitX();
    std::array<Segment, num_segs> g;
    // Hip to hip, pulled in so its ends stay inside the thighs' outer edge.
    const Eigen::Vector3d hip_in = 0.6 * (at(Joint::right_hip) - at(Joint::left_hip)) / 2.0;
    g[pelvis_seg] = {at(Joint::left_hip) + hip_in + 0.025 * H * up, at(Joint::right_hip) - hip_in + 0.025 * H * up,
                     0.068 * f * H, 0.062 * f * H, 0.068 * f * H, 0.062 * f * H, up, index(Joint::pelvis), -1, false};
    g[abdomen] = {at(Joint::pelvis) + 0.01 * H * up, at(Joint::spine2), 0.085 * f * H, 0.062 * f * H, 0.088 * f * H,
                  0.062 * f * H, right, index(Joint::spine1), index(Joint::spine2)};
    g[chest] = {at(Joint::spine2), at(Joint::spine3) + 0.055 * H * up, 0.092 * f * H, 0.066 * f * H, 0.085 * f * H,
                0.06 * f * H, right, index(Joint::spine2), index(Joint::spine3)};
    g[neck_seg] = {at(Joint::neck), at(Joint::head), 0.028 * f * H, 0.028 * f * H, 0.026 * f * H, 0.026 * f * H, right,
                   index(Joint::neck), index(Joint::head)};
    g[head_seg] = {at(Joint::head) + 0.03 * H * up + 0.01 * H * fwd, at(Joint::head) + 0.075 * H * up + 0.005 * H * fwd,
                   0.046 * H, 0.055 * H, 0.044 * H, 0.052 * H, right, index(Joint::head), -1};
    for (const bool left : {true, false}) {
        const double sx = left ? -1.0 : 1.0;
        auto J = [&](Joint l, Joint r) { return left ? l : r; };
        const Eigen::Vector3d wrist = at(J(Joint::left_wrist, Joint::right_wrist));
        const Eigen::Vector3d forearm_dir = (wrist - at(J(Joint::left_elbow, Joint::right_elbow))).normalized();
        g[left ? l_collar : r_collar] = {at(J(Joint::left_collar, Joint::right_collar)),
                                         at(J(Joint::left_shoulder, Joint::right_shoulder)),
                                         0.036 * f * H, 0.034 * f * H, 0.032 * f * H, 0.032 * f * H, fwd,
                                         index(J(Joint::left_collar, Joint::right_collar)),
                                         index(J(Joint::left_shoulder, Joint::right_shoulder))};
        g[left ? l_upper_arm : r_upper_arm] = {at(J(Joint::left_shoulder, Joint::right_shoulder)),
                                               at(J(Joint::left_elbow, Joint::right_elbow)), 0.029 * f * H,
                                               0.029 * f * H, 0.022 * f * H, 0.022 * f * H, fwd,
                                               index(J(Joint::left_shoulder, Joint::right_shoulder)),
                                               index(J(Joint::left_elbow, Joint::right_elbow))};
        g[left ? l_forearm : r_forearm] = {at(J(Joint::left_elbow, Joint::right_elbow)), wrist, 0.022 * f * H,
                                           0.02 * f * H, 0.017 * f * H, 0.014 * f * H, fwd,
                                           index(J(Joint::left_elbow, Joint::right_elbow)),
                                           index(J(Joint::left_wrist, Joint::right_wrist))};
        g[left ? l_hand : r_hand] = {wrist + 0.01 * H * forearm_dir, wrist + 0.1 * H * forearm_dir, 0.025 * H,
                                     0.012 * H, 0.022 * H, 0.009 * H, fwd,
                                     index(J(Joint::left_wrist, Joint::right_wrist)), -1};
        g[left ? l_thigh : r_thigh] = {at(J(Joint::left_hip, Joint::right_hip)), at(J(Joint::left_knee, Joint::right_knee)),
                                       0.052 * f * H, 0.052 * f * H, 0.033 * f * H, 0.033 * f * H, right,
                                       index(J(Joint::left_hip, Joint::right_hip)),
                                       index(J(Joint::left_knee, Joint::right_knee))};
        g[left ? l_shin : r_shin] = {at(J(Joint::left_knee, Joint::right_knee)),
                                     at(J(Joint::left_ankle, Joint::right_ankle)), 0.032 * f * H, 0.034 * f * H,
                                     0.02 * f * H, 0.021 * f * H, right, index(J(Joint::left_knee, Joint::right_knee)),
                                     index(J(Joint::left_ankle, Joint::right_ankle))};
        // The sole touches the floor at rest: each end's vertical radius equals its height.
        const Eigen::Vector3d ankle = at(J(Joint::left_ankle, Joint::right_ankle));
        const Eigen::Vector3d ball = at(J(Joint::left_foot, Joint::right_foot));
        const double rh_a = 0.02 * H, rh_b = 0.011 * H;
        g[left ? l_foot_seg : r_foot_seg] = {Eigen::Vector3d(ankle.x(), ankle.y() - 0.02 * H, rh_a),
                                             Eigen::Vector3d(ball.x() + sx * 0.002 * H, ball.y() + 0.04 * H, rh_b),
                                             0.024 * H, rh_a, 0.027 * H, rh_b, right,
                                             index(J(Joint::left_ankle, Joint::right_ankle)),
                                             index(J(Joint::left_foot, Joint::right_foot))};
    }
    return g;
}

constexpr int ring_points = 16;
constexpr int cap_rings = 4;
constexpr int body_rings = 7;

// Appends one closed capsule; returns the axial parameter s of each new vertex (0 at a, 1 at b,
// beyond for the caps).
std::vector<double> add_capsule(geometry::TriangleMesh& m, const Segment& g)
{
    const Eigen::Vector3d axis = g.b - g.a;
    const double len = axis.norm();
    const Eigen::Vector3d d = axis / len;
    Eigen::Vector3d u = g.side - g.side.dot(d) * d;
    if (u.norm() < 1e-6) {
        u = d.unitOrthogonal();
    }
    u.normalize();
    const Eigen::Vector3d v = d.cross(u);
    std::vector<double> s_of;
    const int base = static_cast<int>(m.vertices.size());
    // Pole at a, rings, pole at b.
    const double cap_a = std::min(g.width_a, g.depth_a), cap_b = std::min(g.width_b, g.depth_b);
    m.vertices.push_back(g.a - cap_a * d);
    s_of.push_back(-cap_a / len);
    struct Ring {
        double axial, scale, t;
    };
    std::vector<Ring> rr;
    for (int i = 1; i <= cap_rings; ++i) {
        const double phi = 0.5 * std::numbers::pi * i / cap_rings;
        rr.push_back({-cap_a * std::cos(phi), std::sin(phi), 0.0});
    }
    for (int i = 1; i < body_rings; ++i) {
        const double t = static_cast<double>(i) / body_rings;
        rr.push_back({t * len, 1.0, t});
    }
    for (int i = cap_rings; i >= 1; --i) {
        const double phi = 0.5 * std::numbers::pi * i / cap_rings;
        rr.push_back({len + cap_b * std::cos(phi), std::sin(phi), 1.0});
    }
    for (const Ring& r : rr) {
        const double w = (1 - r.t) * g.width_a + r.t * g.width_b;
        const double dep = (1 - r.t) * g.depth_a + r.t * g.depth_b;
        for (int k = 0; k < ring_points; ++k) {
            const double psi = 2.0 * std::numbers::pi * k / ring_points;
            m.vertices.push_back(g.a + r.axial * d + r.scale * (std::cos(psi) * w * u + std::sin(psi) * dep * v));
            s_of.push_back(r.axial / len);
        }
    }
    m.vertices.push_back(g.b + cap_b * d);
    s_of.push_back(1.0 + cap_b / len);
    const int nr = static_cast<int>(rr.size());
    const int pole_b = base + 1 + nr * ring_points;
    auto at = [&](int ring, int k) { return base + 1 + ring * ring_points + (k % ring_points); };
    // Outward: around d the ring runs u → v, counter-clockwise seen from b.
    for (int k = 0; k < ring_points; ++k) {
        m.faces.emplace_back(base, at(0, k + 1), at(0, k));
        for (int r = 0; r + 1 < nr; ++r) {
            m.faces.emplace_back(at(r, k), at(r, k + 1), at(r + 1, k + 1));
            m.faces.emplace_back(at(r, k), at(r + 1, k + 1), at(r + 1, k));
        }
        m.faces.emplace_back(pole_b, at(nr - 1, k), at(nr - 1, k + 1));
    }
    return s_of;
}

double smoothstep(double x)
{
    x = std::clamp(x, 0.0, 1.0);
    return x * x * (3 - 2 * x);
}

struct MarkerDef {
    std::string_view name;
    Seg seg;
    double t;
    Eigen::Vector3d dir; // body axes: x right, y forward, z up (left-side markers as placed on the left)
};

// Anatomical placement of each SSM2 marker on the segment surfaces, left side; right-side markers
// mirror it (x → −x). Where the set is asymmetric (LBUST / RBUSTLO, RFRM2IN) both are listed.
std::vector<MarkerDef> marker_defs()
{
    using V = Eigen::Vector3d;
    std::vector<MarkerDef> left = {
        {"ANK", l_shin, 1.0, V(-1, 0, 0)},         {"FWT", pelvis_seg, 0.15, V(-0.3, 1, 0.2)},
        {"BAK", chest, 0.6, V(-0.5, -1, 0)},        {"BCEP", l_upper_arm, 0.5, V(0, 1, 0.4)},
        {"BSH", chest, 0.9, V(-0.8, -0.6, 0.2)},    {"BUM", pelvis_seg, 0.15, V(-0.2, -1, -0.4)},
        {"CHEECK", head_seg, 0.25, V(-0.6, 1, 0)},  {"ELB", l_upper_arm, 1.0, V(0, -1, 0)},
        {"ELBIN", l_upper_arm, 0.95, V(0, 1, 0)},   {"FIN", l_hand, 1.0, V(-1, 0, 0)},
        {"FRM2", l_forearm, 0.5, V(0, 0, 1)},       {"FTHI", l_thigh, 0.4, V(0, 1, 0)},
        {"FTHIIN", l_thigh, 0.35, V(1, 0.3, 0)},    {"HEE", l_foot_seg, 0.0, V(0, -1, 0.2)},
        {"IWR", l_forearm, 1.0, V(0, 1, 0)},        {"KNE", l_thigh, 1.0, V(-1, 0, 0)},
        {"KNI", l_thigh, 1.0, V(1, 0, 0)},          {"MT1", l_foot_seg, 0.75, V(1, 0, 0.2)},
        {"MT5", l_foot_seg, 0.7, V(-1, 0, 0.2)},    {"NWST", abdomen, 0.5, V(-1, 0.3, 0)},
        {"OWR", l_forearm, 1.0, V(0, -1, 0)},       {"BWT", pelvis_seg, 0.3, V(-0.2, -1, 0.3)},
        {"RSTBEEF", l_foot_seg, 0.5, V(0, 0, 1)},   {"SHO", l_upper_arm, 0.0, V(0, 0, 1)},
        {"THI", l_thigh, 0.5, V(-1, 0, 0)},         {"THMB", l_hand, 0.3, V(0, 1, 0)},
        {"TIB", l_shin, 0.45, V(0, 1, 0)},          {"TOE", l_foot_seg, 1.0, V(0, 1, 0.3)},
        {"FHD", head_seg, 0.8, V(-0.4, 1, 0.3)},    {"BHD", head_seg, 0.75, V(-0.4, -1, 0.2)},
    };
    std::vector<MarkerDef> all;
    auto find = [&](std::string_view stem) -> const MarkerDef& {
        for (const auto& m : left) {
            if (m.name == stem) {
                return m;
            }
        }
        throw MotionError(fmt::format("marker table: no '{}' (this is a bug)", stem));
    };
    for (const std::string_view name : marker_names) {
        if (name == "C7") {
            all.push_back({name, neck_seg, 0.0, V(0, -1, 0.3)});
        } else if (name == "CLAV") {
            all.push_back({name, chest, 1.0, V(0, 1, 0.3)});
        } else if (name == "STRN") {
            all.push_back({name, chest, 0.55, V(0, 1, 0)});
        } else if (name == "T8") {
            all.push_back({name, chest, 0.45, V(0, -1, 0)});
        } else if (name == "MBLLY") {
            all.push_back({name, abdomen, 0.3, V(0, 1, 0)});
        } else if (name == "LBUST") {
            all.push_back({name, chest, 0.5, V(-0.45, 1, 0)});
        } else if (name == "RBUSTLO") {
            all.push_back({name, chest, 0.35, V(0.45, 1, 0)});
        } else if (name == "RFRM2IN") {
            all.push_back({name, r_forearm, 0.5, V(0, 0, -1)});
        } else if (name[0] == 'L') {
            MarkerDef m = find(name.substr(1));
            m.name = name;
            all.push_back(m);
        } else {
            MarkerDef m = find(name.substr(1));
            m.name = name;
            m.seg = mirror_seg(m.seg);
            m.dir.x() = -m.dir.x();
            if (m.seg == pelvis_seg) { // it runs from the left hip to the right one
                m.t = 1.0 - m.t;
            }
            all.push_back(m);
        }
    }
    return all;
}

} // namespace

std::string_view marker_name(int m)
{
    return m >= 0 && m < kNumMarkers ? marker_names[static_cast<std::size_t>(m)] : std::string_view("?");
}

int marker_index(std::string_view name)
{
    for (int m = 0; m < kNumMarkers; ++m) {
        if (marker_names[static_cast<std::size_t>(m)] == name) {
            return m;
        }
    }
    return -1;
}

const std::array<int, 6>& foot_markers()
{
    static const std::array<int, 6> feet = {marker_index("RHEE"), marker_index("RTOE"), marker_index("RRSTBEEF"),
                                            marker_index("LHEE"), marker_index("LTOE"), marker_index("LRSTBEEF")};
    return feet;
}

BodyModel::BodyModel(const BodyShape& shape) : skeleton_(Skeleton::from_shape(shape))
{
    const auto segs = segments_of(skeleton_);
    const auto& parents = joint_parents();
    std::array<std::pair<std::size_t, std::size_t>, num_segs> range{};
    for (int si = 0; si < num_segs; ++si) {
        const Segment& g = segs[static_cast<std::size_t>(si)];
        const std::size_t first = rest_mesh_.vertices.size();
        const std::vector<double> s_of = add_capsule(rest_mesh_, g);
        range[static_cast<std::size_t>(si)] = {first, rest_mesh_.vertices.size()};
        // Blend over the last fifth at each end: half-and-half at the joint, rigid inside.
        constexpr double zone = 0.2;
        const int parent = parents[static_cast<std::size_t>(g.joint)];
        for (const double s : s_of) {
            Skin k;
            k.joint = {g.joint, g.joint};
            if (g.blend_a && parent >= 0 && s < zone) {
                k.joint[1] = parent;
                k.weight = 0.5 + 0.5 * smoothstep(s / zone);
            } else if (g.child >= 0 && s > 1.0 - zone) {
                k.joint[1] = g.child;
                k.weight = 0.5 + 0.5 * smoothstep((1.0 - s) / zone);
            }
            skin_.push_back(k);
        }
    }

    // Each marker: the vertex of its segment nearest the ray from the axis point outwards.
    const std::vector<MarkerDef> defs = marker_defs();
    for (int m = 0; m < kNumMarkers; ++m) {
        const MarkerDef& def = defs[static_cast<std::size_t>(m)];
        const Segment& g = segs[def.seg];
        const Eigen::Vector3d c = g.a + def.t * (g.b - g.a);
        const Eigen::Vector3d dir = def.dir.normalized();
        const auto [first, last] = range[def.seg];
        double best = INFINITY;
        std::size_t pick = first;
        for (std::size_t v = first; v < last; ++v) {
            const Eigen::Vector3d r = rest_mesh_.vertices[v] - c;
            const double along = r.dot(dir);
            if (along <= 0) {
                continue;
            }
            const double off = (r - along * dir).norm();
            if (off < best) {
                best = off;
                pick = v;
            }
        }
        const auto mu = static_cast<std::size_t>(m);
        marker_vertex_[mu] = static_cast<int>(pick);
        marker_joint_[mu] = g.joint;
        marker_offset_[mu] = rest_mesh_.vertices[pick] - skeleton_.rest[static_cast<std::size_t>(g.joint)];
    }
}

Eigen::Matrix3Xd BodyModel::vertices(const JointTransforms& j) const
{
    Eigen::Matrix3Xd out(3, static_cast<Eigen::Index>(rest_mesh_.vertices.size()));
    for (std::size_t v = 0; v < rest_mesh_.vertices.size(); ++v) {
        const Skin& k = skin_[v];
        auto moved = [&](int joint) {
            const auto ju = static_cast<std::size_t>(joint);
            return Eigen::Vector3d(j.position[ju] + j.rotation[ju] * (rest_mesh_.vertices[v] - skeleton_.rest[ju]));
        };
        out.col(static_cast<Eigen::Index>(v)) =
            k.joint[0] == k.joint[1] ? moved(k.joint[0]) : Eigen::Vector3d(k.weight * moved(k.joint[0]) + (1 - k.weight) * moved(k.joint[1]));
    }
    return out;
}

geometry::TriangleMesh BodyModel::posed_mesh(const JointTransforms& j) const
{
    geometry::TriangleMesh m;
    const Eigen::Matrix3Xd v = vertices(j);
    m.vertices.reserve(static_cast<std::size_t>(v.cols()));
    for (Eigen::Index c = 0; c < v.cols(); ++c) {
        m.vertices.emplace_back(v.col(c));
    }
    m.faces = rest_mesh_.faces;
    return m;
}

Markers BodyModel::markers(const JointTransforms& j) const
{
    Markers out;
    for (int m = 0; m < kNumMarkers; ++m) {
        const auto mu = static_cast<std::size_t>(m);
        const auto ju = static_cast<std::size_t>(marker_joint_[mu]);
        out.col(m) = j.position[ju] + j.rotation[ju] * marker_offset_[mu];
    }
    return out;
}

} // namespace inhabit::motion
