#include <inhabit/geometry/atomic_file.hpp>
#include <inhabit/geometry/error.hpp>
#include <inhabit/geometry/hash.hpp>
#include <inhabit/motion/dataset.hpp>
#include <inhabit/motion/error.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <numbers>
#include <set>
#include <sstream>

namespace inhabit::motion {

namespace fs = std::filesystem;

Pose WindowSet::local_pose(std::size_t window, int frame) const
{
    Eigen::VectorXd feat(kPoseFeatures);
    const std::size_t first =
        (window * static_cast<std::size_t>(length) + static_cast<std::size_t>(frame)) * kPoseFeatures;
    for (int i = 0; i < kPoseFeatures; ++i) {
        feat[i] = poses[first + static_cast<std::size_t>(i)];
    }
    return pose_from_features(feat);
}

namespace {

constexpr std::array<std::string_view, kNumLabels> label_names = {"walk", "turn",     "start_stop",
                                                                  "sit",  "stand_up", "lie"};
constexpr std::array<char, 8> magic{'I', 'N', 'H', 'B', 'M', 'O', 'C', 'P'};

std::vector<std::string> split(std::string_view line, char sep)
{
    std::vector<std::string> out;
    std::size_t start = 0;
    for (;;) {
        const std::size_t end = line.find(sep, start);
        out.emplace_back(
            line.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start));
        if (end == std::string_view::npos) {
            return out;
        }
        start = end + 1;
    }
}

std::string trim(std::string s)
{
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) {
        s.pop_back();
    }
    std::size_t i = 0;
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) {
        ++i;
    }
    return s.substr(i);
}

struct IndexRow {
    fs::path file;
    std::string name; // relative to the mocap folder
    int subject = 0;
    std::uint32_t category = 0;
    std::uint32_t tags = 0;
};

std::vector<IndexRow> read_indices(const fs::path& folder, std::vector<std::string>& rejected)
{
    std::vector<fs::path> indices;
    std::error_code ec;
    for (fs::recursive_directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
        if (it->is_regular_file() && it->path().filename() == "INDEX.tsv") {
            indices.push_back(it->path());
        }
    }
    if (indices.empty()) {
        throw MotionError(fmt::format("mocap folder '{}': no INDEX.tsv in it or below", folder.string()));
    }
    std::sort(indices.begin(), indices.end());
    std::vector<IndexRow> rows;
    std::set<fs::path> seen;
    for (const fs::path& index : indices) {
        std::ifstream in(index);
        std::string line;
        std::getline(in, line);
        const std::vector<std::string> header = split(trim(line), '\t');
        auto column = [&](std::string_view name) {
            const auto it = std::find(header.begin(), header.end(), name);
            return it == header.end() ? -1 : static_cast<int>(it - header.begin());
        };
        const int c_file = column("file"), c_subject = column("subject"), c_cat = column("category"),
                  c_tags = column("tags");
        if (c_file < 0 || c_subject < 0 || c_cat < 0) {
            throw MotionError(fmt::format("'{}' lacks a file, subject or category column", index.string()));
        }
        while (std::getline(in, line)) {
            if (trim(line).empty()) {
                continue;
            }
            const std::vector<std::string> cells = split(line, '\t');
            const auto cell = [&](int c) {
                return c >= 0 && c < static_cast<int>(cells.size()) ? trim(cells[static_cast<std::size_t>(c)])
                                                                    : std::string();
            };
            IndexRow r;
            const std::string file = cell(c_file);
            // Paths are relative to the index, or (for rows naming a sibling folder) to its parent.
            r.file = index.parent_path() / file;
            if (!fs::exists(r.file)) {
                r.file = index.parent_path().parent_path() / file;
            }
            r.name = fs::relative(r.file, folder, ec).generic_string();
            if (!fs::exists(r.file)) {
                rejected.push_back(fmt::format("{}: listed in {} but missing", file, index.string()));
                continue;
            }
            const fs::path canonical = fs::weakly_canonical(r.file, ec);
            if (!seen.insert(canonical).second) {
                continue;
            }
            try {
                r.subject = std::stoi(cell(c_subject));
            } catch (const std::exception&) {
                rejected.push_back(fmt::format("{}: subject '{}' is not a number", r.name, cell(c_subject)));
                continue;
            }
            r.category = parse_label(cell(c_cat));
            if (r.category == 0) {
                rejected.push_back(fmt::format("{}: unknown category '{}'", r.name, cell(c_cat)));
                continue;
            }
            r.tags = r.category | parse_labels(cell(c_tags));
            rows.push_back(r);
        }
    }
    return rows;
}

double heading(const JointTransforms& j)
{
    const Eigen::Vector3d x = j.position[index(Joint::right_hip)] - j.position[index(Joint::left_hip)];
    return std::atan2(x.y(), x.x());
}

void append_window(WindowSet& set, const std::vector<Pose>& poses, const std::vector<JointTransforms>& joints,
                   const std::vector<Markers>& markers, int clip, int start, std::uint32_t labels,
                   bool validation)
{
    WindowSet::Window w;
    w.clip = clip;
    w.start = start;
    w.labels = labels;
    w.validation = validation;
    w.frame = BodyFrame::from_joints(joints[static_cast<std::size_t>(start)]);
    for (int k = 0; k < set.length; ++k) {
        const auto f = static_cast<std::size_t>(start + k);
        for (int m = 0; m < kNumMarkers; ++m) {
            const Eigen::Vector3d p = w.frame.to_local(Eigen::Vector3d(markers[f].col(m)));
            set.markers.insert(set.markers.end(), {static_cast<float>(p.x()), static_cast<float>(p.y()),
                                                   static_cast<float>(p.z())});
        }
        for (int j = 0; j < kNumJoints; ++j) {
            const Eigen::Vector3d p = w.frame.to_local(joints[f].position[static_cast<std::size_t>(j)]);
            set.joints.insert(set.joints.end(), {static_cast<float>(p.x()), static_cast<float>(p.y()),
                                                 static_cast<float>(p.z())});
        }
        const auto feat = pose_to_features(w.frame.to_local(poses[f]));
        for (int i = 0; i < kPoseFeatures; ++i) {
            set.poses.push_back(static_cast<float>(feat[i]));
        }
    }
    set.windows.push_back(w);
}

} // namespace

std::string_view label_name(int bit)
{
    return bit >= 0 && bit < kNumLabels ? label_names[static_cast<std::size_t>(bit)] : std::string_view("?");
}

std::uint32_t parse_label(std::string_view name)
{
    for (int b = 0; b < kNumLabels; ++b) {
        if (label_names[static_cast<std::size_t>(b)] == name) {
            return 1u << b;
        }
    }
    return 0;
}

std::uint32_t parse_labels(std::string_view list)
{
    std::uint32_t bits = 0;
    for (const std::string& s : split(list, ',')) {
        bits |= parse_label(trim(s));
    }
    return bits;
}

double MocapDataset::seconds(std::uint32_t label, bool validation) const
{
    // Motion covered, not windows counted: overlapping windows and augmented copies do not add time.
    double s = 0.0;
    for (const auto& w : primitives.windows) {
        const ClipInfo& c = clips[static_cast<std::size_t>(w.clip)];
        if ((w.labels & label) && w.validation == validation && c.variant.empty() &&
            w.start % primitives.length == 0) {
            s += primitives.length / fps;
        }
    }
    return s;
}

std::uint32_t window_labels(const Skeleton& skeleton, const std::vector<JointTransforms>& frames, double fps,
                            std::uint32_t clip_tags, std::uint32_t clip_category)
{
    const std::size_t n = frames.size();
    if (n < 2) {
        return clip_category;
    }
    const double T = static_cast<double>(n - 1) / fps;
    const double h0 = skeleton.pelvis_height();
    std::vector<double> speed(n - 1);
    double z_mean = 0.0, path = 0.0, turning = 0.0;
    for (std::size_t f = 0; f < n; ++f) {
        z_mean += frames[f].position[0].z() / static_cast<double>(n);
        if (f + 1 < n) {
            const double step = (frames[f + 1].position[0] - frames[f].position[0]).head<2>().norm();
            speed[f] = step * fps;
            path += step;
            double d = heading(frames[f + 1]) - heading(frames[f]);
            d = std::remainder(d, 2.0 * std::numbers::pi);
            turning += d;
        }
    }
    const std::size_t q = std::max<std::size_t>(1, speed.size() / 4);
    double v0 = 0.0, v1 = 0.0;
    for (std::size_t i = 0; i < q; ++i) {
        v0 += speed[i] / static_cast<double>(q);
        v1 += speed[speed.size() - 1 - i] / static_cast<double>(q);
    }
    const double rate = (frames.back().position[0].z() - frames.front().position[0].z()) / T;
    std::uint32_t l = 0;
    if (z_mean < 0.4 * h0) {
        l |= label::lie;
    } else if (rate < -0.2) {
        l |= label::sit;
    } else if (rate > 0.2) {
        l |= label::stand_up;
    } else if (z_mean < 0.8 * h0) {
        l |= label::sit;
    }
    if (path / T > 0.3) {
        l |= label::walk;
    }
    if (std::abs(turning) / T > 45.0 * std::numbers::pi / 180.0) {
        l |= label::turn;
    }
    if (std::min(v0, v1) < 0.15 && std::max(v0, v1) > 0.5) {
        l |= label::start_stop;
    }
    const std::uint32_t kept = l & clip_tags;
    return kept ? kept : clip_category;
}

MocapDataset build_dataset(const fs::path& folder, const DatasetOptions& options,
                           const std::function<void(const std::string&)>& log)
{
    if (!(options.fps > 0.0)) {
        throw MotionError(fmt::format("dataset: frame rate {} must be positive", options.fps));
    }
    if (options.speeds.empty() || std::any_of(options.speeds.begin(), options.speeds.end(),
                                              [](double v) { return !(v > 0.1 && v < 10.0); })) {
        throw MotionError("dataset: speed factors must be given and lie in (0.1, 10)");
    }
    if (options.primitive_stride < 1) {
        throw MotionError(
            fmt::format("dataset: window stride {} must be at least 1", options.primitive_stride));
    }
    MocapDataset data;
    data.fps = options.fps;
    data.body = options.body;
    const BodyModel body(options.body);
    const std::vector<IndexRow> rows = read_indices(folder, data.rejected);
    const std::set<int> validation(options.validation_subjects.begin(), options.validation_subjects.end());
    for (const IndexRow& row : rows) {
        try {
            const BvhClip clip = read_bvh(row.file);
            const RetargetMap* map = detect_map(clip);
            if (!map) {
                throw MotionError(
                    fmt::format("{}: a skeleton none of the mapping tables knows (root '{}', {} joints)",
                                row.name, clip.joints.front().name, clip.joints.size()));
            }
            const RetargetResult r = retarget(clip, *map, body, options.retarget, row.name);
            // Variants: the clip itself, then each augmentation (other speeds, the mirror image).
            struct Variant {
                std::string name;
                Motion motion;
            };
            std::vector<Variant> variants;
            for (const double speed : options.speeds) {
                Motion src = r.motion;
                src.fps *= speed; // played faster: the same frames in less time
                Variant v{speed == 1.0 ? std::string() : fmt::format("speed {:.2f}", speed),
                          resample(src, options.fps)};
                if (options.mirror) {
                    variants.push_back(
                        {v.name.empty() ? std::string("mirrored") : v.name + ", mirrored", mirror(v.motion)});
                }
                variants.push_back(std::move(v));
            }
            std::stable_sort(variants.begin(), variants.end(), [](const Variant& a, const Variant& b) {
                return a.name.empty() && !b.name.empty();
            });
            const Motion& m = variants.front().motion;
            if (m.frames.size() < static_cast<std::size_t>(data.primitives.length)) {
                throw MotionError(fmt::format("{}: {} frames at {} fps is shorter than one primitive",
                                              row.name, m.frames.size(), options.fps));
            }
            const std::size_t first_clip = data.clips.size();
            for (const Variant& v : variants) {
                const Motion& vm = v.motion;
                if (vm.frames.size() < static_cast<std::size_t>(data.primitives.length)) {
                    continue;
                }
                ClipInfo info;
                info.file = row.name;
                info.variant = v.name;
                info.subject = row.subject;
                info.category = row.category;
                info.tags = row.tags;
                info.mapping = map->name;
                info.frames = static_cast<int>(vm.frames.size());
                info.validation = validation.count(row.subject) > 0;
                info.foot_contact = foot_contact_score(body.skeleton(), vm);
                info.mean_floor_shift = r.mean_floor_shift;
                const int clip_id = static_cast<int>(data.clips.size());
                data.clips.push_back(info);

                std::vector<JointTransforms> joints(vm.frames.size());
                std::vector<Markers> markers(vm.frames.size());
                for (std::size_t f = 0; f < vm.frames.size(); ++f) {
                    joints[f] = body.joints(vm.frames[f]);
                    markers[f] = body.markers(joints[f]);
                }
                for (WindowSet* set : {&data.primitives, &data.sequences}) {
                    const int stride = set == &data.primitives ? options.primitive_stride : set->length;
                    for (int s = 0; s + set->length <= info.frames; s += stride) {
                        const std::vector<JointTransforms> span(joints.begin() + s,
                                                                joints.begin() + s + set->length);
                        const std::uint32_t labels =
                            window_labels(body.skeleton(), span, options.fps, row.tags, row.category);
                        append_window(*set, vm.frames, joints, markers, clip_id, s, labels, info.validation);
                    }
                }
            }
            const ClipInfo& info = data.clips[first_clip];
            if (log) {
                log(fmt::format("{:24} subject {:3} {:10} {:15} {:5.1f} s  contact {:.3f}{}", row.name,
                                row.subject, label_name(std::countr_zero(row.category)), map->name,
                                m.duration(), info.foot_contact, info.validation ? "  (validation)" : ""));
            }
        } catch (const MotionError& e) {
            data.rejected.push_back(e.what());
            if (log) {
                log(fmt::format("rejected: {}", e.what()));
            }
        }
    }
    return data;
}

// ---------------------------------------------------------------------------------------------
// File format: magic, version, JSON metadata (clips, windows, frames), float arrays, checksum.

void write_dataset(const fs::path& file, const MocapDataset& data)
{
    if (file.has_parent_path()) {
        std::error_code ec; // a folder that cannot be made shows as the write error below
        fs::create_directories(file.parent_path(), ec);
    }
    nlohmann::json meta;
    meta["fps"] = data.fps;
    meta["body"] = {{"height", data.body.height}, {"build", data.body.build}};
    meta["rejected"] = data.rejected;
    for (const ClipInfo& c : data.clips) {
        meta["clips"].push_back({{"file", c.file},
                                 {"variant", c.variant},
                                 {"subject", c.subject},
                                 {"category", c.category},
                                 {"tags", c.tags},
                                 {"mapping", c.mapping},
                                 {"frames", c.frames},
                                 {"validation", c.validation},
                                 {"foot_contact", c.foot_contact},
                                 {"mean_floor_shift", c.mean_floor_shift}});
    }
    if (data.clips.empty()) {
        meta["clips"] = nlohmann::json::array();
    }
    for (const WindowSet* set : {&data.primitives, &data.sequences}) {
        nlohmann::json s;
        s["length"] = set->length;
        s["windows"] = nlohmann::json::array();
        for (const auto& w : set->windows) {
            std::vector<double> frame(w.frame.rotation.data(), w.frame.rotation.data() + 9);
            frame.insert(frame.end(), w.frame.origin.data(), w.frame.origin.data() + 3);
            s["windows"].push_back({w.clip, w.start, w.labels, w.validation, frame});
        }
        meta["sets"].push_back(s);
    }
    const std::string json = meta.dump();
    std::string buf(magic.begin(), magic.end());
    auto put = [&](const void* p, std::size_t n) { buf.append(static_cast<const char*>(p), n); };
    const std::uint32_t version = MocapDataset::format_version, reserved = 0;
    put(&version, 4);
    put(&reserved, 4);
    const std::uint64_t json_size = json.size();
    put(&json_size, 8);
    buf += json;
    for (const WindowSet* set : {&data.primitives, &data.sequences}) {
        for (const std::vector<float>* v : {&set->markers, &set->joints, &set->poses}) {
            const std::uint64_t n = v->size();
            put(&n, 8);
            put(v->data(), v->size() * sizeof(float));
        }
    }
    geometry::Hash64 h;
    h.bytes(buf.data(), buf.size());
    const std::uint64_t sum = h.digest();
    put(&sum, 8);

    try {
        geometry::write_atomically(file, "dataset", [&](std::ostream& out) {
            out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
        });
    } catch (const geometry::GeometryError& e) {
        throw MotionError(e.what());
    }
}

MocapDataset read_dataset(const fs::path& file)
{
    std::ifstream in(file, std::ios::binary);
    if (!in) {
        throw MotionError(fmt::format("cannot open dataset '{}'", file.string()));
    }
    std::ostringstream ss;
    ss << in.rdbuf();
    const std::string buf = ss.str();
    const std::string what = file.string();
    if (buf.size() < 32 || !std::equal(magic.begin(), magic.end(), buf.begin())) {
        throw MotionError(fmt::format("'{}' is not an Inhabit mocap dataset", what));
    }
    std::size_t pos = 8;
    auto get = [&](void* p, std::size_t n) {
        if (pos + n > buf.size()) {
            throw MotionError(fmt::format("'{}' is truncated", what));
        }
        std::memcpy(p, buf.data() + pos, n);
        pos += n;
    };
    std::uint32_t version = 0, reserved = 0;
    get(&version, 4);
    get(&reserved, 4);
    if (version != MocapDataset::format_version) {
        throw MotionError(
            fmt::format("'{}' has format version {}, this build reads {}: rebuild it with inhabit-dataset",
                        what, version, MocapDataset::format_version));
    }
    std::uint64_t stored = 0;
    std::memcpy(&stored, buf.data() + buf.size() - 8, 8);
    geometry::Hash64 h;
    h.bytes(buf.data(), buf.size() - 8);
    if (h.digest() != stored) {
        throw MotionError(fmt::format("'{}' fails its checksum (damaged or truncated)", what));
    }
    std::uint64_t json_size = 0;
    get(&json_size, 8);
    if (json_size > buf.size()) {
        throw MotionError(fmt::format("'{}' is damaged (metadata size)", what));
    }
    const nlohmann::json meta = nlohmann::json::parse(buf.substr(pos, json_size), nullptr, false);
    pos += json_size;
    if (meta.is_discarded()) {
        throw MotionError(fmt::format("'{}' has unreadable metadata", what));
    }
    MocapDataset d;
    try {
        d.fps = meta.at("fps").get<double>();
        d.body.height = meta.at("body").at("height").get<double>();
        d.body.build = meta.at("body").at("build").get<double>();
        d.rejected = meta.at("rejected").get<std::vector<std::string>>();
        for (const auto& c : meta.at("clips")) {
            ClipInfo i;
            i.file = c.at("file").get<std::string>();
            i.variant = c.at("variant").get<std::string>();
            i.subject = c.at("subject").get<int>();
            i.category = c.at("category").get<std::uint32_t>();
            i.tags = c.at("tags").get<std::uint32_t>();
            i.mapping = c.at("mapping").get<std::string>();
            i.frames = c.at("frames").get<int>();
            i.validation = c.at("validation").get<bool>();
            i.foot_contact = c.at("foot_contact").get<double>();
            i.mean_floor_shift = c.at("mean_floor_shift").get<double>();
            d.clips.push_back(i);
        }
        const auto& sets = meta.at("sets");
        if (sets.size() != 2) {
            throw MotionError("two window sets expected");
        }
        int si = 0;
        for (WindowSet* set : {&d.primitives, &d.sequences}) {
            const auto& s = sets.at(static_cast<std::size_t>(si++));
            set->length = s.at("length").get<int>();
            for (const auto& w : s.at("windows")) {
                WindowSet::Window win;
                win.clip = w.at(0).get<int>();
                win.start = w.at(1).get<int>();
                win.labels = w.at(2).get<std::uint32_t>();
                win.validation = w.at(3).get<bool>();
                const auto frame = w.at(4).get<std::vector<double>>();
                if (frame.size() != 12) {
                    throw MotionError("a window frame needs 12 numbers");
                }
                win.frame.rotation = Eigen::Map<const Eigen::Matrix3d>(frame.data());
                win.frame.origin = Eigen::Map<const Eigen::Vector3d>(frame.data() + 9);
                if (win.clip < 0 || win.clip >= static_cast<int>(d.clips.size())) {
                    throw MotionError("a window names a clip that is not there");
                }
                set->windows.push_back(win);
            }
        }
    } catch (const nlohmann::json::exception& e) {
        throw MotionError(fmt::format("'{}' has bad metadata: {}", what, e.what()));
    } catch (const MotionError& e) {
        throw MotionError(fmt::format("'{}' has bad metadata: {}", what, e.what()));
    }
    for (WindowSet* set : {&d.primitives, &d.sequences}) {
        const std::size_t frames = set->windows.size() * static_cast<std::size_t>(set->length);
        const std::array<std::size_t, 3> expect = {frames * kNumMarkers * 3, frames * kNumJoints * 3,
                                                   frames * static_cast<std::size_t>(kPoseFeatures)};
        int a = 0;
        for (std::vector<float>* v : {&set->markers, &set->joints, &set->poses}) {
            std::uint64_t n = 0;
            get(&n, 8);
            if (n != expect[static_cast<std::size_t>(a++)]) {
                throw MotionError(
                    fmt::format("'{}' is damaged: an array of {} values where the windows need {}", what, n,
                                expect[static_cast<std::size_t>(a - 1)]));
            }
            v->resize(n);
            get(v->data(), n * sizeof(float));
        }
    }
    if (pos + 8 != buf.size()) {
        throw MotionError(fmt::format("'{}' has {} unexpected bytes at the end", what, buf.size() - pos - 8));
    }
    return d;
}

} // namespace inhabit::motion
