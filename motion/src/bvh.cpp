#include <inhabit/motion/bvh.hpp>
#include <inhabit/motion/error.hpp>

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

namespace inhabit::motion {

namespace {

bool iequals(std::string_view a, std::string_view b)
{
    if (a.size() != b.size()) {
        return false;
    }
    for (std::size_t i = 0; i < a.size(); ++i) {
        if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i]))) {
            return false;
        }
    }
    return true;
}

// Whitespace tokens with line numbers, for the hierarchy.
class Lexer {
public:
    Lexer(std::string_view text, std::string_view what) : text_(text), what_(what) {}

    std::string_view next()
    {
        skip_space();
        if (pos_ >= text_.size()) {
            fail("the file ends inside the HIERARCHY section (truncated?)");
        }
        const std::size_t start = pos_;
        while (pos_ < text_.size() && !std::isspace(static_cast<unsigned char>(text_[pos_]))) {
            ++pos_;
        }
        return text_.substr(start, pos_ - start);
    }
    void expect(std::string_view word)
    {
        const std::string_view t = next();
        if (!iequals(t, word)) {
            fail(fmt::format("expected '{}', found '{}'", word, t));
        }
    }
    double number()
    {
        const std::string_view t = next();
        return parse_number(t);
    }
    double parse_number(std::string_view t) const
    {
        double v = 0.0;
        const char* b = t.data();
        const char* e = t.data() + t.size();
        if (!t.empty() && *b == '+') {
            ++b;
        }
        const auto r = std::from_chars(b, e, v);
        if (r.ec != std::errc() || r.ptr != e) {
            fail(fmt::format("'{}' is not a number", t));
        }
        if (!std::isfinite(v)) {
            fail(fmt::format("non-finite value '{}'", t));
        }
        return v;
    }
    [[noreturn]] void fail(const std::string& message) const
    {
        throw MotionError(fmt::format("{}: line {}: {}", what_, line(), message));
    }
    std::size_t line() const { return 1 + static_cast<std::size_t>(std::count(text_.begin(), text_.begin() + static_cast<std::ptrdiff_t>(std::min(pos_, text_.size())), '\n')); }
    std::size_t position() const { return pos_; }
    void skip_space()
    {
        while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) {
            ++pos_;
        }
    }
    void skip_to_line_end()
    {
        while (pos_ < text_.size() && text_[pos_] != '\n') {
            ++pos_;
        }
    }

private:
    std::string_view text_;
    std::string_view what_;
    std::size_t pos_ = 0;
};

Channel parse_channel(Lexer& lex, std::string_view t)
{
    if (iequals(t, "Xposition")) return Channel::xpos;
    if (iequals(t, "Yposition")) return Channel::ypos;
    if (iequals(t, "Zposition")) return Channel::zpos;
    if (iequals(t, "Xrotation")) return Channel::xrot;
    if (iequals(t, "Yrotation")) return Channel::yrot;
    if (iequals(t, "Zrotation")) return Channel::zrot;
    lex.fail(fmt::format("unknown channel '{}'", t));
}

std::string_view channel_name(Channel c)
{
    switch (c) {
    case Channel::xpos: return "Xposition";
    case Channel::ypos: return "Yposition";
    case Channel::zpos: return "Zposition";
    case Channel::xrot: return "Xrotation";
    case Channel::yrot: return "Yrotation";
    case Channel::zrot: return "Zrotation";
    }
    return "?";
}

void parse_joint(Lexer& lex, BvhClip& clip, int parent, int& channels)
{
    BvhJoint j;
    j.name = std::string(lex.next());
    j.parent = parent;
    lex.expect("{");
    lex.expect("OFFSET");
    for (int k = 0; k < 3; ++k) {
        j.offset[k] = lex.number();
    }
    lex.expect("CHANNELS");
    const double n = lex.number();
    if (n < 0 || n > 6 || n != std::floor(n)) {
        lex.fail(fmt::format("joint '{}' declares {} channels (0 to 6 allowed)", j.name, n));
    }
    for (int k = 0; k < static_cast<int>(n); ++k) {
        j.channels.push_back(parse_channel(lex, lex.next()));
    }
    j.first_channel = channels;
    channels += static_cast<int>(n);
    const int self = static_cast<int>(clip.joints.size());
    clip.joints.push_back(j);
    for (;;) {
        const std::string_view t = lex.next();
        if (t == "}") {
            return;
        }
        if (iequals(t, "JOINT")) {
            parse_joint(lex, clip, self, channels);
        } else if (iequals(t, "End")) {
            lex.expect("Site");
            lex.expect("{");
            lex.expect("OFFSET");
            Eigen::Vector3d e;
            for (int k = 0; k < 3; ++k) {
                e[k] = lex.number();
            }
            lex.expect("}");
            clip.joints[static_cast<std::size_t>(self)].has_end_site = true;
            clip.joints[static_cast<std::size_t>(self)].end_site = e;
        } else {
            lex.fail(fmt::format("unexpected '{}' in joint '{}'", t, clip.joints[static_cast<std::size_t>(self)].name));
        }
    }
}

Eigen::Matrix3d axis_rotation(Channel c, double degrees)
{
    const double a = degrees * std::numbers::pi / 180.0;
    switch (c) {
    case Channel::xrot: return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix();
    case Channel::yrot: return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix();
    case Channel::zrot: return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    default: return Eigen::Matrix3d::Identity();
    }
}

} // namespace

int BvhClip::find(std::string_view name) const
{
    for (std::size_t j = 0; j < joints.size(); ++j) {
        if (joints[j].name == name) {
            return static_cast<int>(j);
        }
    }
    return -1;
}

Eigen::Matrix3d BvhClip::local_rotation(int joint, int frame) const
{
    const BvhJoint& j = joints[static_cast<std::size_t>(joint)];
    Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
    for (std::size_t k = 0; k < j.channels.size(); ++k) {
        r = r * axis_rotation(j.channels[k], frames(frame, j.first_channel + static_cast<int>(k)));
    }
    return r;
}

Eigen::Vector3d BvhClip::local_translation(int joint, int frame) const
{
    const BvhJoint& j = joints[static_cast<std::size_t>(joint)];
    Eigen::Vector3d t = j.offset;
    for (std::size_t k = 0; k < j.channels.size(); ++k) {
        const double v = frames(frame, j.first_channel + static_cast<int>(k));
        switch (j.channels[k]) {
        case Channel::xpos: t.x() += v; break;
        case Channel::ypos: t.y() += v; break;
        case Channel::zpos: t.z() += v; break;
        default: break;
        }
    }
    return t;
}

BvhClip parse_bvh(std::string_view text, std::string_view what)
{
    Lexer lex(text, what);
    BvhClip clip;
    lex.expect("HIERARCHY");
    lex.expect("ROOT");
    int channels = 0;
    parse_joint(lex, clip, -1, channels);
    if (channels == 0) {
        lex.fail("the hierarchy has no channels");
    }
    lex.expect("MOTION");
    lex.expect("Frames:");
    const double n = lex.number();
    if (n < 1 || n != std::floor(n) || n > 1e8) {
        lex.fail(fmt::format("'Frames: {}' must be a positive whole number", n));
    }
    lex.expect("Frame");
    lex.expect("Time:");
    clip.frame_time = lex.number();
    if (!(clip.frame_time > 0.0) || clip.frame_time > 10.0) {
        lex.fail(fmt::format("frame time {} s must be positive (and at most 10 s)", clip.frame_time));
    }
    lex.skip_to_line_end();
    // One frame per line, exactly `channels` values.
    const auto frames = static_cast<int>(n);
    clip.frames.resize(frames, channels);
    std::size_t pos = lex.position();
    std::size_t line = lex.line();
    int f = 0;
    while (pos < text.size()) {
        std::size_t end = text.find('\n', pos);
        if (end == std::string_view::npos) {
            end = text.size();
        }
        ++line;
        const std::string_view row = text.substr(pos, end - pos);
        pos = end + 1;
        std::size_t i = 0;
        int c = 0;
        bool any = false;
        while (i < row.size()) {
            while (i < row.size() && std::isspace(static_cast<unsigned char>(row[i]))) {
                ++i;
            }
            if (i >= row.size()) {
                break;
            }
            const std::size_t s = i;
            while (i < row.size() && !std::isspace(static_cast<unsigned char>(row[i]))) {
                ++i;
            }
            any = true;
            if (f >= frames) {
                throw MotionError(fmt::format("{}: line {}: more frames than 'Frames: {}' declares", what, line, frames));
            }
            if (c >= channels) {
                throw MotionError(fmt::format("{}: line {}: frame {} has more than the {} values the hierarchy declares",
                                              what, line, f, channels));
            }
            double v = 0.0;
            const std::string_view tok = row.substr(s, i - s);
            const char* b = tok.data();
            if (*b == '+') {
                ++b;
            }
            const auto r = std::from_chars(b, tok.data() + tok.size(), v);
            if (r.ec != std::errc() || r.ptr != tok.data() + tok.size()) {
                throw MotionError(fmt::format("{}: line {}: '{}' is not a number", what, line, tok));
            }
            if (!std::isfinite(v)) {
                throw MotionError(fmt::format("{}: line {}: frame {} has a non-finite value '{}'", what, line, f, tok));
            }
            clip.frames(f, c++) = v;
        }
        if (!any) {
            continue;
        }
        if (c != channels && pos >= text.size()) {
            throw MotionError(fmt::format("{}: truncated: the last frame ({}) has {} of its {} values", what, f, c, channels));
        }
        if (c != channels) {
            throw MotionError(fmt::format("{}: line {}: frame {} has {} values, the hierarchy declares {} channels",
                                          what, line, f, c, channels));
        }
        ++f;
    }
    if (f != frames) {
        throw MotionError(fmt::format("{}: truncated: {} of the {} frames 'Frames:' declares", what, f, frames));
    }
    return clip;
}

BvhClip read_bvh(const std::filesystem::path& file)
{
    std::ifstream in(file, std::ios::binary);
    if (!in) {
        throw MotionError(fmt::format("cannot open BVH file '{}'", file.string()));
    }
    std::ostringstream ss;
    ss << in.rdbuf();
    return parse_bvh(ss.str(), file.string());
}

std::string format_bvh(const BvhClip& clip)
{
    std::string out = "HIERARCHY\n";
    std::vector<std::vector<int>> children(clip.joints.size());
    for (std::size_t j = 1; j < clip.joints.size(); ++j) {
        children[static_cast<std::size_t>(clip.joints[j].parent)].push_back(static_cast<int>(j));
    }
    std::vector<int> order; // the order a reader assigns channels in: depth-first, as written
    auto write = [&](auto&& self, int j, int depth) -> void {
        order.push_back(j);
        const BvhJoint& b = clip.joints[static_cast<std::size_t>(j)];
        const std::string pad(static_cast<std::size_t>(2 * depth), ' ');
        out += fmt::format("{}{} {}\n{}{{\n", pad, depth == 0 ? "ROOT" : "JOINT", b.name, pad);
        out += fmt::format("{}  OFFSET {:.6f} {:.6f} {:.6f}\n", pad, b.offset.x(), b.offset.y(), b.offset.z());
        out += fmt::format("{}  CHANNELS {}", pad, b.channels.size());
        for (const Channel c : b.channels) {
            out += fmt::format(" {}", channel_name(c));
        }
        out += "\n";
        for (const int c : children[static_cast<std::size_t>(j)]) {
            self(self, c, depth + 1);
        }
        if (b.has_end_site) {
            out += fmt::format("{}  End Site\n{}  {{\n{}    OFFSET {:.6f} {:.6f} {:.6f}\n{}  }}\n", pad, pad, pad,
                               b.end_site.x(), b.end_site.y(), b.end_site.z(), pad);
        }
        out += fmt::format("{}}}\n", pad);
    };
    write(write, 0, 0);
    out += fmt::format("MOTION\nFrames: {}\nFrame Time: {:.8f}\n", clip.num_frames(), clip.frame_time);
    for (int f = 0; f < clip.num_frames(); ++f) {
        bool first = true;
        for (const int j : order) {
            const BvhJoint& b = clip.joints[static_cast<std::size_t>(j)];
            for (std::size_t k = 0; k < b.channels.size(); ++k) {
                if (!first) {
                    out += ' ';
                }
                out += fmt::format("{:.6f}", clip.frames(f, b.first_channel + static_cast<int>(k)));
                first = false;
            }
        }
        out += "\n";
    }
    return out;
}

void write_bvh(const std::filesystem::path& file, const BvhClip& clip)
{
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out << format_bvh(clip);
    out.close();
    if (!out) {
        throw MotionError(fmt::format("cannot write BVH file '{}'", file.string()));
    }
}

BvhPose bvh_forward_kinematics(const BvhClip& clip, int frame)
{
    if (frame < 0 || frame >= clip.num_frames()) {
        throw MotionError(fmt::format("BVH frame {} is outside [0, {})", frame, clip.num_frames()));
    }
    BvhPose p;
    const std::size_t n = clip.joints.size();
    p.position.resize(n);
    p.rotation.resize(n);
    p.end_site.assign(n, Eigen::Vector3d::Zero());
    for (std::size_t j = 0; j < n; ++j) {
        const int parent = clip.joints[j].parent;
        const Eigen::Matrix3d r = clip.local_rotation(static_cast<int>(j), frame);
        const Eigen::Vector3d t = clip.local_translation(static_cast<int>(j), frame);
        if (parent < 0) {
            p.rotation[j] = r;
            p.position[j] = t;
        } else {
            const auto pu = static_cast<std::size_t>(parent);
            p.rotation[j] = p.rotation[pu] * r;
            p.position[j] = p.position[pu] + p.rotation[pu] * t;
        }
        if (clip.joints[j].has_end_site) {
            p.end_site[j] = p.position[j] + p.rotation[j] * clip.joints[j].end_site;
        }
    }
    return p;
}

Eigen::Matrix3d BvhAxes::basis() const
{
    if (up == Up::z) {
        return Eigen::Matrix3d::Identity();
    }
    // y-up, facing +z, left +x  →  z-up, facing +y, right +x.
    Eigen::Matrix3d c;
    c << -1, 0, 0, 0, 0, 1, 0, 1, 0;
    return c;
}

BvhClip motion_to_bvh(const Skeleton& skeleton, const Motion& motion, const BvhAxes& axes)
{
    if (motion.frames.empty() || !(motion.fps > 0.0)) {
        throw MotionError("BVH export: the motion has no frames or no frame rate");
    }
    if (!(axes.unit > 0.0)) {
        throw MotionError("BVH export: the unit must be positive");
    }
    const Eigen::Matrix3d c = axes.basis();
    const Eigen::Matrix3d ct = c.transpose();
    const double to_file = 1.0 / axes.unit;
    const auto& parents = joint_parents();
    const double H = skeleton.shape.height;
    BvhClip clip;
    int channels = 0;
    for (int j = 0; j < kNumJoints; ++j) {
        BvhJoint b;
        b.name = std::string(joint_name(j));
        b.parent = parents[static_cast<std::size_t>(j)];
        b.offset = j == 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(ct * skeleton.offset[static_cast<std::size_t>(j)] * to_file);
        if (j == 0) {
            b.channels = {Channel::xpos, Channel::ypos, Channel::zpos};
        }
        b.channels.insert(b.channels.end(), {Channel::zrot, Channel::xrot, Channel::yrot});
        b.first_channel = channels;
        channels += static_cast<int>(b.channels.size());
        const Joint jj = static_cast<Joint>(j);
        Eigen::Vector3d end = Eigen::Vector3d::Zero();
        if (jj == Joint::head) {
            end = Eigen::Vector3d(0, 0, 0.125 * H);
        } else if (jj == Joint::left_wrist || jj == Joint::right_wrist) {
            end = Eigen::Vector3d(jj == Joint::left_wrist ? -0.1 * H : 0.1 * H, 0, 0);
        } else if (jj == Joint::left_foot || jj == Joint::right_foot) {
            end = Eigen::Vector3d(0, 0.05 * H, 0);
        }
        if (end.norm() > 0) {
            b.has_end_site = true;
            b.end_site = ct * end * to_file;
        }
        clip.joints.push_back(b);
    }
    clip.frame_time = 1.0 / motion.fps;
    clip.frames.resize(static_cast<Eigen::Index>(motion.frames.size()), channels);
    for (std::size_t f = 0; f < motion.frames.size(); ++f) {
        const Pose& p = motion.frames[f];
        const auto row = static_cast<Eigen::Index>(f);
        clip.frames.block<1, 3>(row, 0) = (ct * p.root * to_file).transpose();
        for (int j = 0; j < kNumJoints; ++j) {
            // Rotations in file axes, as Z·X·Y Euler angles in degrees.
            const Eigen::Matrix3d r = ct * p.local[static_cast<std::size_t>(j)].normalized().toRotationMatrix() * c;
            const Eigen::Vector3d e = r.eulerAngles(2, 0, 1) * 180.0 / std::numbers::pi;
            clip.frames.block<1, 3>(row, clip.joints[static_cast<std::size_t>(j)].first_channel + (j == 0 ? 3 : 0)) =
                e.transpose();
        }
    }
    return clip;
}

Motion bvh_to_motion(const BvhClip& clip, const BvhAxes& axes)
{
    // Joints by name: the file lists them depth-first, not in the canonical order.
    std::array<int, kNumJoints> column{};
    for (int j = 0; j < kNumJoints; ++j) {
        const int k = clip.find(joint_name(j));
        if (k < 0) {
            throw MotionError(fmt::format("BVH import: no joint '{}': not a canonical-body file", joint_name(j)));
        }
        const int parent = joint_parents()[static_cast<std::size_t>(j)];
        const int kp = clip.joints[static_cast<std::size_t>(k)].parent;
        if ((parent < 0) != (kp < 0) || (parent >= 0 && clip.joints[static_cast<std::size_t>(kp)].name != joint_name(parent))) {
            throw MotionError(fmt::format("BVH import: joint '{}' has another parent than the canonical body's", joint_name(j)));
        }
        column[static_cast<std::size_t>(j)] = k;
    }
    const Eigen::Matrix3d c = axes.basis();
    Motion m;
    m.fps = clip.fps();
    for (int f = 0; f < clip.num_frames(); ++f) {
        Pose p;
        p.root = c * clip.local_translation(column[0], f) * axes.unit;
        for (int j = 0; j < kNumJoints; ++j) {
            p.local[static_cast<std::size_t>(j)] =
                Eigen::Quaterniond(c * clip.local_rotation(column[static_cast<std::size_t>(j)], f) * c.transpose());
        }
        m.frames.push_back(p);
    }
    return m;
}

} // namespace inhabit::motion
