#include <inhabit/geometry/atomic_file.hpp>
#include <inhabit/motion/gltf.hpp>
#include <inhabit/viewer/viewer.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <stdexcept>
#include <string_view>
#include <tuple>

namespace inhabit::viewer {

namespace detail {
extern const std::string_view kScript; // viewer_assets.cpp, generated
extern const std::string_view kPage;
} // namespace detail

namespace {

using nlohmann::json;

std::string base64(const std::vector<std::uint8_t>& in)
{
    static constexpr char digits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((in.size() + 2) / 3 * 4);
    for (std::size_t i = 0; i < in.size(); i += 3) {
        const std::uint32_t n = (std::uint32_t{in[i]} << 16) |
                                (i + 1 < in.size() ? std::uint32_t{in[i + 1]} << 8 : 0U) |
                                (i + 2 < in.size() ? std::uint32_t{in[i + 2]} : 0U);
        out.push_back(digits[(n >> 18) & 63]);
        out.push_back(digits[(n >> 12) & 63]);
        out.push_back(i + 1 < in.size() ? digits[(n >> 6) & 63] : '=');
        out.push_back(i + 2 < in.size() ? digits[n & 63] : '=');
    }
    return out;
}

json navmesh(const geometry::Navmesh& n)
{
    json v = json::array(), t = json::array();
    for (const auto& p : n.vertices()) {
        v.push_back(p.x());
        v.push_back(p.y());
    }
    for (const auto& tri : n.triangles()) {
        t.insert(t.end(), {tri[0], tri[1], tri[2]});
    }
    return {{"v", v}, {"t", t}};
}

// The template with each marker replaced once, by position in the template (so nothing inserted
// is searched again).
std::string fill(std::string_view page,
                 const std::vector<std::pair<std::string_view, std::string_view>>& parts)
{
    std::vector<std::tuple<std::size_t, std::size_t, std::string_view>> at;
    for (const auto& [marker, with] : parts) {
        const auto pos = page.find(marker);
        if (pos == std::string_view::npos) {
            throw std::logic_error("viewer page template without " + std::string(marker));
        }
        at.emplace_back(pos, marker.size(), with);
    }
    std::sort(at.begin(), at.end());
    std::string out;
    std::size_t from = 0;
    for (const auto& [pos, len, with] : at) {
        out.append(page.substr(from, pos - from));
        out.append(with);
        from = pos + len;
    }
    out.append(page.substr(from));
    return out;
}

std::string html_escape(const std::string& s)
{
    std::string out;
    for (const char c : s) {
        switch (c) {
        case '<':
            out += "&lt;";
            break;
        case '>':
            out += "&gt;";
            break;
        case '&':
            out += "&amp;";
            break;
        default:
            out.push_back(c);
        }
    }
    return out;
}

} // namespace

std::string viewer_html(const ViewerPage& p)
{
    if (p.body == nullptr || p.motion == nullptr || p.motion->frames.empty()) {
        throw std::invalid_argument("the viewer needs a body and a motion with frames");
    }
    json layers;
    if (p.navmeshes != nullptr) {
        layers["loose"] = navmesh(p.navmeshes->loose);
        layers["tight"] = navmesh(p.navmeshes->tight);
    }
    layers["path"] = json::array();
    for (const auto& q : p.path) {
        layers["path"].push_back({q.x(), q.y()});
    }
    layers["waypoints"] = json::array();
    for (const auto& q : p.waypoints) {
        layers["waypoints"].push_back({q.x(), q.y(), q.z()});
    }
    layers["goals"] = json::array();
    for (const auto& q : p.goals) {
        layers["goals"].push_back({q.x(), q.y(), q.z()});
    }
    layers["trajectory"] = json::array();
    for (const auto& f : p.motion->frames) {
        layers["trajectory"].push_back({f.root.x(), f.root.y(), f.root.z()});
    }
    const std::vector<std::uint8_t> glb = motion::motion_glb(*p.body, *p.motion, {p.scene, "inhabit"});
    json data{{"title", p.title},       {"fps", p.motion->fps}, {"frames", p.motion->frames.size()},
              {"body", "inhabit body"}, {"layers", layers},     {"glb", base64(glb)}};
    json joints = json::array();
    for (int j = 0; j < motion::kNumJoints; ++j) {
        joints.push_back(std::string(motion::joint_name(j)));
    }
    data["joints"] = joints;
    if (!p.live.empty()) {
        data["live"] = p.live;
    }
    std::string text = data.dump();
    // JSON inside <script>: "</" would end the element.
    for (std::size_t at = text.find("</"); at != std::string::npos; at = text.find("</", at + 3)) {
        text.replace(at, 2, "<\\/");
    }
    const std::string title = html_escape(p.title);
    return fill(detail::kPage, {{"@TITLE@", title}, {"@DATA@", text}, {"@SCRIPT@", detail::kScript}});
}

std::string live_frame_json(std::uint32_t index, const Eigen::Vector3d& root, const std::vector<double>& wxyz)
{
    return json{{"i", index}, {"r", {root.x(), root.y(), root.z()}}, {"q", wxyz}}.dump();
}

void write_viewer(const std::filesystem::path& file, const ViewerPage& page)
{
    const std::string html = viewer_html(page);
    geometry::write_atomically(file, "viewer page", [&](std::ostream& out) { out << html; });
}

} // namespace inhabit::viewer
