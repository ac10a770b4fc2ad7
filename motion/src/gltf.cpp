#include <inhabit/geometry/atomic_file.hpp>
#include <inhabit/motion/error.hpp>
#include <inhabit/motion/gltf.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cstring>
#include <numbers>

namespace inhabit::motion {

namespace {

using nlohmann::json;

// The binary chunk and the bufferViews/accessors that index it.
class Buffer {
public:
    /// A view of `count` elements of `type` ("SCALAR", "VEC3", ...) with component `component`
    /// (5126 float, 5125 uint32, 5121 uint8); returns the accessor index.
    template <class T>
    int add(json& doc, const std::vector<T>& data, int component, const char* type, int count, int target = 0,
            json min = nullptr, json max = nullptr)
    {
        while (bytes_.size() % 4 != 0) {
            bytes_.push_back(0);
        }
        const std::size_t offset = bytes_.size();
        const std::size_t length = data.size() * sizeof(T);
        bytes_.resize(offset + length);
        std::memcpy(bytes_.data() + offset, data.data(), length);
        json view{{"buffer", 0}, {"byteOffset", offset}, {"byteLength", length}};
        if (target != 0) {
            view["target"] = target;
        }
        doc["bufferViews"].push_back(view);
        json acc{{"bufferView", doc["bufferViews"].size() - 1},
                 {"componentType", component},
                 {"count", count},
                 {"type", type}};
        if (!min.is_null()) {
            acc["min"] = min;
            acc["max"] = max;
        }
        doc["accessors"].push_back(acc);
        return static_cast<int>(doc["accessors"].size() - 1);
    }
    const std::vector<std::uint8_t>& bytes() const { return bytes_; }

private:
    std::vector<std::uint8_t> bytes_;
};

constexpr int kFloat = 5126, kUint32 = 5125, kUint8 = 5121;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;

std::vector<Eigen::Vector3d> vertex_normals(const std::vector<Eigen::Vector3d>& v,
                                            const std::vector<Eigen::Vector3i>& f)
{
    std::vector<Eigen::Vector3d> n(v.size(), Eigen::Vector3d::Zero());
    for (const auto& t : f) {
        const Eigen::Vector3d a =
            (v[static_cast<std::size_t>(t[1])] - v[static_cast<std::size_t>(t[0])])
                .cross(v[static_cast<std::size_t>(t[2])] - v[static_cast<std::size_t>(t[0])]);
        for (int k = 0; k < 3; ++k) {
            n[static_cast<std::size_t>(t[k])] += a; // area-weighted
        }
    }
    for (auto& x : n) {
        x = x.norm() > 0 ? Eigen::Vector3d(x.normalized()) : Eigen::Vector3d::UnitZ();
    }
    return n;
}

// POSITION, NORMAL and indices of a mesh; returns the primitive's attributes + indices.
json add_geometry(json& doc, Buffer& buf, const std::vector<Eigen::Vector3d>& vertices,
                  const std::vector<Eigen::Vector3i>& faces)
{
    std::vector<float> pos, nor;
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e30), hi = Eigen::Vector3d::Constant(-1e30);
    const auto normals = vertex_normals(vertices, faces);
    for (std::size_t i = 0; i < vertices.size(); ++i) {
        const Eigen::Vector3f p = vertices[i].cast<float>();
        lo = lo.cwiseMin(p.cast<double>());
        hi = hi.cwiseMax(p.cast<double>());
        pos.insert(pos.end(), {p.x(), p.y(), p.z()});
        const Eigen::Vector3f q = normals[i].cast<float>();
        nor.insert(nor.end(), {q.x(), q.y(), q.z()});
    }
    std::vector<std::uint32_t> idx;
    for (const auto& f : faces) {
        idx.insert(idx.end(), {static_cast<std::uint32_t>(f[0]), static_cast<std::uint32_t>(f[1]),
                               static_cast<std::uint32_t>(f[2])});
    }
    const int n = static_cast<int>(vertices.size());
    const int p = buf.add(doc, pos, kFloat, "VEC3", n, kArrayBuffer, json::array({lo.x(), lo.y(), lo.z()}),
                          json::array({hi.x(), hi.y(), hi.z()}));
    const int nm = buf.add(doc, nor, kFloat, "VEC3", n, kArrayBuffer);
    const int i = buf.add(doc, idx, kUint32, "SCALAR", static_cast<int>(idx.size()), kElementArrayBuffer);
    return json{{"attributes", {{"POSITION", p}, {"NORMAL", nm}}}, {"indices", i}};
}

int material(json& doc, const std::string& name, const std::array<double, 4>& rgba, double roughness = 0.8)
{
    doc["materials"].push_back(
        {{"name", name},
         {"pbrMetallicRoughness",
          {{"baseColorFactor", rgba}, {"metallicFactor", 0.0}, {"roughnessFactor", roughness}}},
         {"doubleSided", true}});
    return static_cast<int>(doc["materials"].size() - 1);
}

std::array<double, 4> category_colour(geometry::Category c)
{
    using geometry::Category;
    switch (c) {
    case Category::room:
        return {0.82, 0.80, 0.76, 1.0};
    case Category::sofa:
    case Category::armchair:
        return {0.35, 0.45, 0.62, 1.0};
    case Category::bed:
        return {0.62, 0.55, 0.70, 1.0};
    case Category::chair:
    case Category::stool:
    case Category::bench:
        return {0.66, 0.48, 0.30, 1.0};
    case Category::table:
    case Category::desk:
        return {0.55, 0.40, 0.26, 1.0};
    default:
        return {0.6, 0.6, 0.6, 1.0};
    }
}

} // namespace

std::vector<std::uint8_t> motion_glb(const BodyModel& body, const Motion& motion, const GltfOptions& o)
{
    if (motion.frames.empty() || !(motion.fps > 0.0)) {
        throw MotionError("glTF export: the motion has no frames or no frame rate");
    }
    const Skeleton& sk = body.skeleton();
    json doc;
    doc["asset"] = {{"version", "2.0"}, {"generator", "Inhabit"}};
    doc["scene"] = 0;
    doc["scenes"] = json::array({{{"name", o.name}, {"nodes", json::array()}}});
    doc["nodes"] = json::array();
    doc["meshes"] = json::array();
    doc["materials"] = json::array();
    doc["accessors"] = json::array();
    doc["bufferViews"] = json::array();
    Buffer buf;

    // Node 0: z up → y up (−90° about x); everything of ours hangs below it.
    const double h = std::sqrt(0.5);
    doc["nodes"].push_back(
        {{"name", "world (z up)"}, {"rotation", {-h, 0.0, 0.0, h}}, {"children", json::array()}});
    doc["scenes"][0]["nodes"].push_back(0);

    // Joints: translation = offset from the parent (the pelvis: its rest position), rotation = rest.
    const int first_joint = static_cast<int>(doc["nodes"].size());
    for (int j = 0; j < kNumJoints; ++j) {
        const Eigen::Vector3d t = j == 0 ? sk.rest[0] : sk.offset[static_cast<std::size_t>(j)];
        doc["nodes"].push_back(
            {{"name", std::string(joint_name(j))}, {"translation", {t.x(), t.y(), t.z()}}});
    }
    for (int j = 0; j < kNumJoints; ++j) {
        const int parent = joint_parents()[static_cast<std::size_t>(j)];
        auto& children =
            parent < 0 ? doc["nodes"][0]["children"] : doc["nodes"][first_joint + parent]["children"];
        if (children.is_null()) {
            children = json::array();
        }
        children.push_back(first_joint + j);
    }

    // The skinned body. Bind pose = rest: joint j sits at rest[j] unrotated, so its inverse bind
    // matrix (relative to the world node) is a translation by −rest[j].
    const geometry::TriangleMesh& mesh = body.rest_mesh();
    json prim = add_geometry(doc, buf, mesh.vertices, mesh.faces);
    std::vector<std::uint8_t> joints;
    std::vector<float> weights;
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
        const BodyModel::VertexSkin s = body.skin(v);
        const bool two = s.joint[1] != s.joint[0] && s.weight < 1.0;
        const auto w = two ? static_cast<float>(s.weight) : 1.0F;
        // Unused slots: joint 0 with weight 0 (the validator flags any other joint there).
        joints.insert(joints.end(), {static_cast<std::uint8_t>(s.joint[0]),
                                     static_cast<std::uint8_t>(two ? s.joint[1] : 0), 0, 0});
        weights.insert(weights.end(), {w, two ? 1.0F - w : 0.0F, 0.0F, 0.0F});
    }
    const int nv = static_cast<int>(mesh.vertices.size());
    prim["attributes"]["JOINTS_0"] = buf.add(doc, joints, kUint8, "VEC4", nv, kArrayBuffer);
    prim["attributes"]["WEIGHTS_0"] = buf.add(doc, weights, kFloat, "VEC4", nv, kArrayBuffer);
    prim["material"] = material(doc, "body", {0.90, 0.62, 0.42, 1.0}, 0.6);
    doc["meshes"].push_back({{"name", o.name + " body"}, {"primitives", json::array({prim})}});
    std::vector<float> ibm;
    for (int j = 0; j < kNumJoints; ++j) {
        const Eigen::Vector3d r = sk.rest[static_cast<std::size_t>(j)];
        const float m[16] = {1,
                             0,
                             0,
                             0,
                             0,
                             1,
                             0,
                             0,
                             0,
                             0,
                             1,
                             0,
                             static_cast<float>(-r.x()),
                             static_cast<float>(-r.y()),
                             static_cast<float>(-r.z()),
                             1}; // column-major
        ibm.insert(ibm.end(), m, m + 16);
    }
    json joint_list = json::array();
    for (int j = 0; j < kNumJoints; ++j) {
        joint_list.push_back(first_joint + j);
    }
    doc["skins"] = json::array({{{"name", o.name + " skeleton"},
                                 {"inverseBindMatrices", buf.add(doc, ibm, kFloat, "MAT4", kNumJoints)},
                                 {"skeleton", first_joint},
                                 {"joints", joint_list}}});
    // The skinned mesh's node is a root: its own transform would be ignored (glTF 2.0 §3.7.3).
    doc["nodes"].push_back({{"name", o.name + " body"}, {"mesh", doc["meshes"].size() - 1}, {"skin", 0}});
    doc["scenes"][0]["nodes"].push_back(doc["nodes"].size() - 1);

    // The scene's objects, in world coordinates under the world node.
    if (o.scene != nullptr) {
        for (const auto& obj : o.scene->objects) {
            if (obj.mesh.empty()) {
                continue;
            }
            json p = add_geometry(doc, buf, obj.mesh.vertices, obj.mesh.faces);
            p["material"] =
                material(doc, std::string(geometry::to_string(obj.category)), category_colour(obj.category));
            doc["meshes"].push_back({{"name", obj.id}, {"primitives", json::array({p})}});
            doc["nodes"].push_back({{"name", obj.id}, {"mesh", doc["meshes"].size() - 1}});
            doc["nodes"][0]["children"].push_back(doc["nodes"].size() - 1);
        }
    }

    // The animation: one sampler per channel on a shared time axis.
    const auto n = static_cast<int>(motion.frames.size());
    std::vector<float> times;
    for (int f = 0; f < n; ++f) {
        times.push_back(static_cast<float>(f / motion.fps));
    }
    const int input = buf.add(doc, times, kFloat, "SCALAR", n, 0, json::array({times.front()}),
                              json::array({times.back()}));
    json samplers = json::array(), channels = json::array();
    auto channel = [&](int node, const char* path, int output) {
        samplers.push_back({{"input", input}, {"output", output}, {"interpolation", "LINEAR"}});
        channels.push_back({{"sampler", samplers.size() - 1}, {"target", {{"node", node}, {"path", path}}}});
    };
    std::vector<float> root;
    for (const auto& p : motion.frames) {
        root.insert(root.end(), {static_cast<float>(p.root.x()), static_cast<float>(p.root.y()),
                                 static_cast<float>(p.root.z())});
    }
    channel(first_joint, "translation", buf.add(doc, root, kFloat, "VEC3", n));
    for (int j = 0; j < kNumJoints; ++j) {
        std::vector<float> rot;
        Eigen::Quaterniond previous = Eigen::Quaterniond::Identity();
        for (const auto& p : motion.frames) {
            Eigen::Quaterniond q = p.local[static_cast<std::size_t>(j)].normalized();
            if (q.dot(previous) < 0) { // the same rotation on the near side: linear blends take the short way
                q.coeffs() = -q.coeffs();
            }
            previous = q;
            rot.insert(rot.end(), {static_cast<float>(q.x()), static_cast<float>(q.y()),
                                   static_cast<float>(q.z()), static_cast<float>(q.w())});
        }
        channel(first_joint + j, "rotation", buf.add(doc, rot, kFloat, "VEC4", n));
    }
    doc["animations"] = json::array({{{"name", o.name}, {"samplers", samplers}, {"channels", channels}}});
    doc["buffers"] = json::array({{{"byteLength", buf.bytes().size()}}});

    // GLB: header, JSON chunk (space-padded), BIN chunk (zero-padded).
    std::string text = doc.dump();
    while (text.size() % 4 != 0) {
        text.push_back(' ');
    }
    std::vector<std::uint8_t> bin = buf.bytes();
    while (bin.size() % 4 != 0) {
        bin.push_back(0);
    }
    std::vector<std::uint8_t> out;
    auto u32 = [&](std::uint32_t v) {
        for (int k = 0; k < 4; ++k) {
            out.push_back(static_cast<std::uint8_t>(v >> (8 * k)));
        }
    };
    u32(0x46546C67U); // "glTF"
    u32(2);
    u32(static_cast<std::uint32_t>(12 + 8 + text.size() + 8 + bin.size()));
    u32(static_cast<std::uint32_t>(text.size()));
    u32(0x4E4F534AU); // "JSON"
    out.insert(out.end(), text.begin(), text.end());
    u32(static_cast<std::uint32_t>(bin.size()));
    u32(0x004E4942U); // "BIN\0"
    out.insert(out.end(), bin.begin(), bin.end());
    return out;
}

void write_motion_glb(const std::filesystem::path& file, const BodyModel& body, const Motion& motion,
                      const GltfOptions& options)
{
    const std::vector<std::uint8_t> bytes = motion_glb(body, motion, options);
    try {
        geometry::write_atomically(file, "glTF motion", [&](std::ostream& out) {
            out.write(reinterpret_cast<const char*>(bytes.data()),
                      static_cast<std::streamsize>(bytes.size()));
        });
    } catch (const std::exception& e) {
        throw MotionError(e.what());
    }
}

} // namespace inhabit::motion
