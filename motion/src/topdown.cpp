#include <inhabit/geometry/atomic_file.hpp>
#include <inhabit/motion/error.hpp>
#include <inhabit/motion/topdown.hpp>

#include <spawn.h>
#include <sys/wait.h>

extern char** environ;

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace inhabit::motion {

namespace {

constexpr double kScale = 100.0; // px per metre

struct Frame2 {
    Eigen::Vector2d lo, hi;
    double x(double v) const { return (v - lo.x()) * kScale; }
    double y(double v) const { return (hi.y() - v) * kScale; } // SVG y points down
};

std::string triangles_path(const Frame2& f, const std::vector<Eigen::Vector2d>& v,
                           const std::vector<std::array<int, 3>>& tris)
{
    std::string d;
    for (const auto& t : tris) {
        const auto& a = v[static_cast<std::size_t>(t[0])];
        const auto& b = v[static_cast<std::size_t>(t[1])];
        const auto& c = v[static_cast<std::size_t>(t[2])];
        d += fmt::format("M{:.1f} {:.1f}L{:.1f} {:.1f}L{:.1f} {:.1f}Z", f.x(a.x()), f.y(a.y()), f.x(b.x()),
                         f.y(b.y()), f.x(c.x()), f.y(c.y()));
    }
    return d;
}

// Blue → red over time.
std::string time_colour(double u)
{
    const int r = static_cast<int>(40 + 215 * u), b = static_cast<int>(255 - 215 * u);
    return fmt::format("rgb({},{},{})", r, 60, b);
}

} // namespace

std::string topdown_svg(const TopdownPlot& p)
{
    // Extent: everything that is drawn.
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
    auto grow = [&](const Eigen::Vector2d& q) {
        lo = lo.cwiseMin(q);
        hi = hi.cwiseMax(q);
    };
    if (p.scene != nullptr) {
        for (const auto& poly : p.scene->floor) {
            std::for_each(poly.begin(), poly.end(), grow);
        }
        for (const auto& o : p.scene->objects) {
            for (const auto& v : o.mesh.vertices) {
                grow(v.head<2>());
            }
        }
    }
    if (p.navmeshes != nullptr) {
        std::for_each(p.navmeshes->loose.vertices().begin(), p.navmeshes->loose.vertices().end(), grow);
    }
    for (const auto& w : p.waypoints) {
        grow(w.head<2>());
    }
    if (p.motion != nullptr) {
        for (const auto& f : p.motion->frames) {
            grow(f.root.head<2>());
        }
    }
    if (!(lo.array() <= hi.array()).all()) {
        throw MotionError("top-down plot: nothing to draw");
    }
    const Frame2 f{lo - Eigen::Vector2d::Constant(0.3), hi + Eigen::Vector2d(0.3, 0.9)};
    const double w = (f.hi.x() - f.lo.x()) * kScale, h = (f.hi.y() - f.lo.y()) * kScale;
    std::string s =
        fmt::format("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{:.0f}\" height=\"{:.0f}\" "
                    "viewBox=\"0 0 {:.0f} {:.0f}\" font-family=\"sans-serif\" font-size=\"14\">\n"
                    "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
                    w, h, w, h);
    if (p.scene != nullptr) {
        for (const auto& poly : p.scene->floor) {
            std::string d;
            for (std::size_t i = 0; i < poly.size(); ++i) {
                d += fmt::format("{}{:.1f} {:.1f}", i == 0 ? "M" : "L", f.x(poly[i].x()), f.y(poly[i].y()));
            }
            s += fmt::format("<path d=\"{}Z\" fill=\"#eeeeee\" stroke=\"#999\"/>\n", d);
        }
    }
    if (p.navmeshes != nullptr) {
        s += fmt::format("<path d=\"{}\" fill=\"#cfe3ff\" stroke=\"none\"/>\n",
                         triangles_path(f, p.navmeshes->tight.vertices(), p.navmeshes->tight.triangles()));
        s += fmt::format("<path d=\"{}\" fill=\"#9cc3f5\" stroke=\"#7aa7e0\" stroke-width=\"0.5\"/>\n",
                         triangles_path(f, p.navmeshes->loose.vertices(), p.navmeshes->loose.triangles()));
    }
    if (p.scene != nullptr) {
        for (const auto& o : p.scene->objects) {
            std::string d;
            for (const auto& t : o.mesh.faces) {
                const Eigen::Vector3d& a = o.mesh.vertices[static_cast<std::size_t>(t[0])];
                const Eigen::Vector3d& b = o.mesh.vertices[static_cast<std::size_t>(t[1])];
                const Eigen::Vector3d& c = o.mesh.vertices[static_cast<std::size_t>(t[2])];
                // Upward-facing triangles above the floor cover a closed object's footprint once; with
                // the downward ones too, the fill's winding would cancel out.
                const double area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
                if (std::max({a.z(), b.z(), c.z()}) < 0.02 || area <= 1e-10) {
                    continue;
                }
                d += fmt::format("M{:.1f} {:.1f}L{:.1f} {:.1f}L{:.1f} {:.1f}Z", f.x(a.x()), f.y(a.y()),
                                 f.x(b.x()), f.y(b.y()), f.x(c.x()), f.y(c.y()));
            }
            if (!d.empty()) {
                s += fmt::format("<path d=\"{}\" fill=\"#555\" fill-opacity=\"0.85\" "
                                 "stroke=\"none\"><title>{}</title></path>\n",
                                 d, o.id);
            }
        }
    }
    if (!p.waypoints.empty()) {
        std::string pts;
        for (const auto& q : p.waypoints) {
            pts += fmt::format("{:.1f},{:.1f} ", f.x(q.x()), f.y(q.y()));
        }
        s += fmt::format("<polyline points=\"{}\" fill=\"none\" stroke=\"#f39c12\" stroke-width=\"3\" "
                         "stroke-dasharray=\"8 5\"/>\n",
                         pts);
        for (const auto& q : p.waypoints) {
            s += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"5\" fill=\"#f39c12\"/>\n", f.x(q.x()),
                             f.y(q.y()));
        }
    }
    int planted = 0, off = 0;
    if (p.motion != nullptr && !p.motion->frames.empty()) {
        const auto& fr = p.motion->frames;
        for (std::size_t t = 1; t < fr.size(); ++t) {
            s += fmt::format("<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"{}\" "
                             "stroke-width=\"3\"/>\n",
                             f.x(fr[t - 1].root.x()), f.y(fr[t - 1].root.y()), f.x(fr[t].root.x()),
                             f.y(fr[t].root.y()),
                             time_colour(static_cast<double>(t) / static_cast<double>(fr.size() - 1)));
        }
        if (p.skeleton != nullptr) {
            std::vector<JointTransforms> fk;
            for (const auto& q : fr) {
                fk.push_back(forward_kinematics(*p.skeleton, q));
            }
            for (const Joint foot : {Joint::left_foot, Joint::right_foot}) {
                const auto j = static_cast<std::size_t>(index(foot));
                const double low = p.skeleton->rest[j].z() + 0.05;
                for (std::size_t t = 1; t + 1 < fk.size(); ++t) {
                    const Eigen::Vector3d& q = fk[t].position[j];
                    const double v =
                        (fk[t + 1].position[j] - fk[t - 1].position[j]).norm() * p.motion->fps / 2.0;
                    if (q.z() < low && v < 0.075) {
                        ++planted;
                        s += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"2.5\" fill=\"#27ae60\"/>\n",
                                         f.x(q.x()), f.y(q.y()));
                    }
                    if (p.navmeshes != nullptr && !p.navmeshes->tight.is_walkable(q.head<2>())) {
                        ++off;
                        s += fmt::format(
                            "<path d=\"M{0:.1f} {1:.1f}l6 6m0 -6l-6 6\" transform=\"translate(-3 -3)\" "
                            "stroke=\"#e74c3c\" stroke-width=\"2\"/>\n",
                            f.x(q.x()), f.y(q.y()));
                    }
                }
            }
        }
        s += fmt::format(
            "<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"7\" fill=\"none\" stroke=\"{}\" stroke-width=\"3\"/>\n",
            f.x(fr.front().root.x()), f.y(fr.front().root.y()), time_colour(0));
    }
    for (const auto& e : p.penetrations) {
        const double r = 3.0 + std::min(e.z(), 0.1) * 60.0; // 3 px … 9 px at 10 cm deep
        s += fmt::format("<path d=\"M{0:.1f} {1:.1f}l{2:.1f} {2:.1f}l{2:.1f} -{2:.1f}l-{2:.1f} -{2:.1f}z\" "
                         "transform=\"translate(-{2:.1f} 0)\" fill=\"#c2255c\" fill-opacity=\"0.7\"/>\n",
                         f.x(e.x()), f.y(e.y()) - r, r);
    }
    s += fmt::format("<text x=\"10\" y=\"22\" font-weight=\"bold\">{}</text>\n", p.title);
    s += fmt::format(
        "<text x=\"10\" y=\"42\" font-size=\"12\">path orange, pelvis blue→red over {:.1f} s, planted feet "
        "green ({}), feet off the tight navmesh red ({})</text>\n"
        "<text x=\"10\" y=\"58\" font-size=\"12\">penetrations magenta ({}); obstacles dark; loose navmesh "
        "mid "
        "blue, tight navmesh light blue</text>\n",
        p.motion != nullptr ? p.motion->duration() : 0.0, planted, off, p.penetrations.size());
    s += "</svg>\n";
    return s;
}

void write_topdown_svg(const std::filesystem::path& file, const TopdownPlot& plot)
{
    const std::string svg = topdown_svg(plot);
    geometry::write_atomically(file, "top-down plot", [&](std::ostream& o) { o << svg; });
}

} // namespace inhabit::motion

namespace inhabit::motion {

std::string svg_to_png(const std::filesystem::path& svg, const std::filesystem::path& png, double scale)
{
    const std::string zoom = fmt::format("{:.3f}", scale);
    const std::vector<std::string> args{"rsvg-convert", "--zoom",   zoom,         "--background-color",
                                        "white",        "--output", png.string(), svg.string()};
    std::vector<char*> argv;
    for (const auto& a : args) {
        argv.push_back(const_cast<char*>(a.c_str()));
    }
    argv.push_back(nullptr);
    pid_t pid = -1;
    if (posix_spawnp(&pid, "rsvg-convert", nullptr, nullptr, argv.data(), environ) != 0) {
        return "rsvg-convert is not installed (Debian: librsvg2-bin)";
    }
    int status = 0;
    if (::waitpid(pid, &status, 0) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        return fmt::format("rsvg-convert could not convert {}", svg.string());
    }
    return {};
}

} // namespace inhabit::motion
