#include <inhabit/geometry/error.hpp>
#include <inhabit/geometry/furniture.hpp>
#include <inhabit/geometry/scene_io.hpp>

#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <numbers>
#include <set>

namespace inhabit::geometry {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

Eigen::Matrix4d to_eigen(const aiMatrix4x4& m)
{
    Eigen::Matrix4d e;
    e << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3, m.d4;
    return e;
}

/// Appends the meshes under `node` (with the accumulated transform) to out.
void collect(const aiScene& scene, const aiNode& node, const Eigen::Matrix4d& parent, TriangleMesh& out,
             std::size_t& meshes)
{
    const Eigen::Matrix4d world = parent * to_eigen(node.mTransformation);
    for (unsigned i = 0; i < node.mNumMeshes; ++i) {
        const aiMesh& m = *scene.mMeshes[node.mMeshes[i]];
        if ((m.mPrimitiveTypes & aiPrimitiveType_TRIANGLE) == 0) {
            continue; // points and lines carry no surface
        }
        ++meshes;
        const int base = static_cast<int>(out.vertices.size());
        for (unsigned v = 0; v < m.mNumVertices; ++v) {
            const Eigen::Vector4d p =
                world * Eigen::Vector4d(m.mVertices[v].x, m.mVertices[v].y, m.mVertices[v].z, 1.0);
            out.vertices.emplace_back(p.head<3>());
        }
        for (unsigned f = 0; f < m.mNumFaces; ++f) {
            const aiFace& face = m.mFaces[f];
            if (face.mNumIndices == 3) {
                out.faces.emplace_back(base + static_cast<int>(face.mIndices[0]),
                                       base + static_cast<int>(face.mIndices[1]),
                                       base + static_cast<int>(face.mIndices[2]));
            }
        }
    }
    for (unsigned c = 0; c < node.mNumChildren; ++c) {
        collect(scene, *node.mChildren[c], world, out, meshes);
    }
}

const aiScene* import(Assimp::Importer& importer, const fs::path& file)
{
    std::error_code ec;
    if (!fs::is_regular_file(file, ec)) {
        throw GeometryError(fmt::format("{}: no such file", file.string()));
    }
    if (fs::file_size(file, ec) == 0) {
        throw GeometryError(fmt::format("{}: the file is empty", file.string()));
    }
    // No JoinIdenticalVertices: it silently merges NaN vertices into others, hiding broken files.
    const unsigned flags = aiProcess_Triangulate | aiProcess_SortByPType;
    const aiScene* scene = importer.ReadFile(file.string(), flags);
    if (scene == nullptr || scene->mRootNode == nullptr) {
        throw GeometryError(
            fmt::format("{}: cannot read it as a mesh ({})", file.string(), importer.GetErrorString()));
    }
    return scene;
}

/// z-up conversion for +Y-up files: (x, y, z) ↦ (x, -z, y).
void to_z_up(TriangleMesh& m, UpAxis up)
{
    if (up == UpAxis::y) {
        for (auto& v : m.vertices) {
            v = Eigen::Vector3d(v.x(), -v.z(), v.y());
        }
    }
}

void check_extent(const TriangleMesh& m, const fs::path& file, double max_extent)
{
    const Eigen::Vector3d size = m.bounds().size();
    if ((size.array() > max_extent).any()) {
        throw GeometryError(
            fmt::format("{}: the mesh is {:.1f} x {:.1f} x {:.1f} m after scaling, larger than {:.0f} m: "
                        "check the unit scale",
                        file.string(), size.x(), size.y(), size.z(), max_extent));
    }
}

} // namespace

LoadedMesh load_mesh_file(const fs::path& file, const MeshLoadOptions& options)
{
    if (!std::isfinite(options.scale) || !(options.scale > 0.0)) {
        throw GeometryError(
            fmt::format("{}: scale must be a positive number, got {}", file.string(), options.scale));
    }
    Assimp::Importer importer;
    const aiScene* scene = import(importer, file);
    LoadedMesh out;
    collect(*scene, *scene->mRootNode, Eigen::Matrix4d::Identity(), out.mesh, out.meshes_in_file);
    validate_mesh(out.mesh, file.string());
    out.cleaned = clean_mesh(out.mesh);
    if (out.mesh.empty()) {
        throw GeometryError(
            fmt::format("{}: no triangles (after removing {} degenerate and {} duplicate ones)",
                        file.string(), out.cleaned.degenerate_removed, out.cleaned.duplicates_removed));
    }
    to_z_up(out.mesh, options.up);
    out.mesh.scale(options.scale);
    check_extent(out.mesh, file, options.max_extent);
    if (options.recentre) {
        const AABB b = out.mesh.bounds();
        out.mesh.transform(
            Eigen::Isometry3d(Eigen::Translation3d(-b.center().x(), -b.center().y(), -b.min.z())));
    }
    return out;
}

std::optional<double> detect_floor_height(const TriangleMesh& mesh, double min_area)
{
    // Upward-facing area per 1 cm height bin; the floor is the lowest 2 cm band with enough area,
    // at the area-weighted mean height of its triangles.
    std::map<long, std::pair<double, double>> bins; // bin → (area, area * z)
    for (const auto& f : mesh.faces) {
        const Eigen::Vector3d& a = mesh.vertices[static_cast<std::size_t>(f[0])];
        const Eigen::Vector3d& b = mesh.vertices[static_cast<std::size_t>(f[1])];
        const Eigen::Vector3d& c = mesh.vertices[static_cast<std::size_t>(f[2])];
        const Eigen::Vector3d n = (b - a).cross(c - a);
        const double area = 0.5 * n.norm();
        if (area <= 0 || n.z() < 0.95 * n.norm()) {
            continue;
        }
        const double z = (a.z() + b.z() + c.z()) / 3.0;
        auto& bin = bins[std::lround(std::floor(z * 100.0))];
        bin.first += area;
        bin.second += area * z;
    }
    for (auto it = bins.begin(); it != bins.end(); ++it) {
        auto [band, weighted] = it->second;
        if (auto next = std::next(it); next != bins.end() && next->first == it->first + 1) {
            band += next->second.first;
            weighted += next->second.second;
        }
        if (band >= min_area) {
            return weighted / band;
        }
    }
    return std::nullopt;
}

Scene load_scene_file(const fs::path& file, const SceneFileOptions& options)
{
    Assimp::Importer importer;
    const aiScene* ai = import(importer, file);
    Scene scene;
    scene.name = file.stem().string();
    // One object per top-level child (furniture in a room file is usually one node each).
    std::vector<const aiNode*> nodes;
    for (unsigned c = 0; c < ai->mRootNode->mNumChildren; ++c) {
        nodes.push_back(ai->mRootNode->mChildren[c]);
    }
    if (ai->mRootNode->mNumMeshes > 0 || nodes.empty()) {
        nodes.insert(nodes.begin(), ai->mRootNode);
    }
    const Eigen::Matrix4d root_inv = nodes.front() == ai->mRootNode
                                         ? Eigen::Matrix4d::Identity()
                                         : to_eigen(ai->mRootNode->mTransformation);
    std::size_t largest = 0;
    double largest_area = -1.0;
    for (const aiNode* node : nodes) {
        SceneObject o;
        std::size_t meshes = 0;
        if (node == ai->mRootNode) {
            // Only the root's own meshes; its children are separate objects.
            aiNode shallow;
            shallow.mTransformation = node->mTransformation;
            shallow.mNumMeshes = node->mNumMeshes;
            shallow.mMeshes = node->mMeshes;
            collect(*ai, shallow, Eigen::Matrix4d::Identity(), o.mesh, meshes);
            shallow.mMeshes = nullptr; // borrowed: aiNode's destructor must not free it
            shallow.mNumMeshes = 0;
        } else {
            collect(*ai, *node, root_inv, o.mesh, meshes);
        }
        validate_mesh(o.mesh, file.string());
        clean_mesh(o.mesh);
        if (o.mesh.empty()) {
            continue;
        }
        to_z_up(o.mesh, options.mesh.up);
        o.mesh.scale(options.mesh.scale);
        o.id = node->mName.length > 0 ? node->mName.C_Str() : fmt::format("object_{}", scene.objects.size());
        o.source = file.string();
        const double area = o.mesh.surface_area();
        if (area > largest_area) {
            largest_area = area;
            largest = scene.objects.size();
        }
        scene.objects.push_back(std::move(o));
    }
    if (scene.objects.empty()) {
        throw GeometryError(fmt::format("{}: no triangles in the file", file.string()));
    }
    scene.objects[largest].category = Category::room;
    // Unique ids: node names repeat in some exporters.
    std::set<std::string> ids;
    for (auto& o : scene.objects) {
        std::string id = o.id;
        for (int k = 2; !ids.insert(id).second; ++k) {
            id = fmt::format("{}_{}", o.id, k);
        }
        o.id = id;
    }
    TriangleMesh all;
    for (const auto& o : scene.objects) {
        all.append(o.mesh);
    }
    check_extent(all, file, options.mesh.max_extent);
    const double floor = options.floor_height ? *options.floor_height
                                              : detect_floor_height(all).value_or(all.bounds().min.z());
    for (auto& o : scene.objects) {
        o.mesh.transform(Eigen::Isometry3d(Eigen::Translation3d(0, 0, -floor)));
    }
    return scene;
}

namespace {

[[noreturn]] void manifest_error(const fs::path& manifest, const std::string& what)
{
    throw GeometryError(fmt::format("{}: {}", manifest.string(), what));
}

Polygon2 read_polygon(const json& j, const fs::path& manifest, const std::string& what)
{
    if (!j.is_array() || j.size() < 3) {
        manifest_error(manifest, fmt::format("{} must be a list of at least 3 [x, y] points", what));
    }
    Polygon2 poly;
    for (const auto& p : j) {
        if (!p.is_array() || p.size() < 2 || !p[0].is_number() || !p[1].is_number()) {
            manifest_error(manifest, fmt::format("{}: every point must be [x, y] numbers", what));
        }
        poly.emplace_back(p[0].get<double>(), p[1].get<double>());
        if (!poly.back().allFinite()) {
            manifest_error(manifest, fmt::format("{}: non-finite coordinate", what));
        }
    }
    return poly;
}

double number(const json& obj, const char* key, double fallback, const fs::path& manifest,
              const std::string& where)
{
    if (!obj.contains(key)) {
        return fallback;
    }
    if (!obj[key].is_number()) {
        manifest_error(manifest, fmt::format("{}: \"{}\" must be a number", where, key));
    }
    const double v = obj[key].get<double>();
    if (!std::isfinite(v)) {
        manifest_error(manifest, fmt::format("{}: \"{}\" is not finite", where, key));
    }
    return v;
}

fs::path resolve_inside(const fs::path& manifest, const fs::path& root, const std::string& relative,
                        const std::string& where)
{
    const fs::path rel(relative);
    if (rel.is_absolute()) {
        manifest_error(manifest,
                       fmt::format("{}: file \"{}\" must be relative to the manifest", where, relative));
    }
    std::error_code ec;
    const fs::path root_c = fs::weakly_canonical(root, ec);
    const fs::path full = fs::weakly_canonical(manifest.parent_path() / rel, ec);
    const auto [r, f] = std::mismatch(root_c.begin(), root_c.end(), full.begin(), full.end());
    if (ec || r != root_c.end()) {
        manifest_error(manifest, fmt::format("{}: file \"{}\" resolves outside the scene root {}", where,
                                             relative, root_c.string()));
    }
    return full;
}

} // namespace

Scene load_manifest(const fs::path& manifest, const fs::path& scene_root)
{
    std::ifstream in(manifest);
    if (!in) {
        throw GeometryError(fmt::format("{}: cannot open the manifest", manifest.string()));
    }
    // The manifest itself must be inside the root, too.
    resolve_inside(manifest, scene_root, manifest.filename().string(), "manifest");
    json j;
    try {
        j = json::parse(in);
    } catch (const json::parse_error& e) {
        manifest_error(manifest, fmt::format("not valid JSON ({})", e.what()));
    }
    if (!j.is_object() || !j.contains("objects") || !j["objects"].is_array()) {
        manifest_error(manifest, "expected an object with an \"objects\" list");
    }
    Scene scene;
    scene.name = j.value("name", manifest.stem().string());
    if (j.contains("floor")) {
        const json& f = j["floor"];
        if (f.is_array() && !f.empty() && f[0].is_array() && !f[0].empty() && f[0][0].is_array()) {
            for (std::size_t i = 0; i < f.size(); ++i) {
                scene.floor.push_back(read_polygon(f[i], manifest, fmt::format("floor[{}]", i)));
            }
        } else {
            scene.floor.push_back(read_polygon(f, manifest, "floor"));
        }
    }
    std::set<std::string> ids;
    for (std::size_t i = 0; i < j["objects"].size(); ++i) {
        const json& o = j["objects"][i];
        const std::string where = fmt::format("objects[{}]", i);
        if (!o.is_object()) {
            manifest_error(manifest, where + " must be an object");
        }
        SceneObject obj;
        obj.id = o.value("id", fmt::format("object_{}", i));
        if (!ids.insert(obj.id).second) {
            manifest_error(manifest, fmt::format("{}: duplicate id \"{}\"", where, obj.id));
        }
        const std::string cat = o.value("category", "other");
        const auto category = category_from_string(cat);
        if (!category) {
            manifest_error(
                manifest,
                fmt::format("{}: unknown category \"{}\" (chair, armchair, stool, sofa, bench, bed, "
                            "table, desk, shelf, other, room)",
                            where, cat));
        }
        obj.category = *category;
        obj.interactable = o.value("interactable", default_interactable(obj.category));

        const int sources = static_cast<int>(o.contains("file")) + static_cast<int>(o.contains("generator")) +
                            static_cast<int>(o.contains("walls"));
        if (sources != 1) {
            manifest_error(manifest, where + ": give exactly one of \"file\", \"generator\" or \"walls\"");
        }
        if (o.contains("file")) {
            MeshLoadOptions opt;
            const std::string up = o.value("up_axis", "z");
            if (up != "z" && up != "y") {
                manifest_error(manifest,
                               fmt::format("{}: up_axis must be \"z\" or \"y\", got \"{}\"", where, up));
            }
            opt.up = up == "y" ? UpAxis::y : UpAxis::z;
            opt.scale = number(o, "scale", 1.0, manifest, where);
            opt.recentre = o.value("recentre", obj.category != Category::room);
            const fs::path file = resolve_inside(manifest, scene_root, o["file"].get<std::string>(), where);
            obj.mesh = load_mesh_file(file, opt).mesh;
            obj.source = file.string();
        } else if (o.contains("generator")) {
            const json& g = o["generator"];
            const auto type = furniture_type_from_string(g.value("type", ""));
            if (!type) {
                manifest_error(manifest,
                               fmt::format("{}: unknown generator type \"{}\"", where, g.value("type", "")));
            }
            FurnitureParams p;
            p.width = number(g, "width", 0.0, manifest, where);
            p.depth = number(g, "depth", 0.0, manifest, where);
            p.seat_height = number(g, "seat_height", 0.0, manifest, where);
            p.back_height = number(g, "back_height", 0.0, manifest, where);
            const auto seed = g.value("seed", std::uint64_t{0});
            obj.mesh = make_furniture(*type, seed, p).mesh;
            obj.source = fmt::format("procedural:{}?seed={}", to_string(*type), seed);
        } else {
            const json& w = o["walls"];
            std::vector<DoorGap> doors;
            for (const auto& d : w.value("doors", json::array())) {
                doors.push_back({d.value("segment", 0), number(d, "offset", 0.0, manifest, where),
                                 number(d, "width", 0.9, manifest, where)});
            }
            obj.mesh = make_walls(read_polygon(w["polyline"], manifest, where + ".walls.polyline"),
                                  w.value("closed", true), number(w, "thickness", 0.1, manifest, where),
                                  number(w, "height", 2.5, manifest, where), doors);
            obj.source = "walls";
        }
        Eigen::Vector3d pos = Eigen::Vector3d::Zero();
        if (o.contains("position")) {
            const json& p = o["position"];
            if (!p.is_array() || p.size() < 2 || p.size() > 3) {
                manifest_error(manifest, where + ": position must be [x, y] or [x, y, z]");
            }
            for (std::size_t k = 0; k < p.size(); ++k) {
                if (!p[k].is_number() || !std::isfinite(p[k].get<double>())) {
                    manifest_error(manifest, where + ": position must be finite numbers");
                }
                pos[static_cast<Eigen::Index>(k)] = p[k].get<double>();
            }
        }
        const double yaw = number(o, "yaw_deg", 0.0, manifest, where) * std::numbers::pi / 180.0;
        obj.transform = Eigen::Translation3d(pos) * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
        obj.mesh.transform(obj.transform);
        scene.objects.push_back(std::move(obj));
    }
    return scene;
}

void export_scene(const Scene& scene, const fs::path& file)
{
    static const std::map<std::string, std::string> kFormats{
        {".glb", "glb2"}, {".gltf", "gltf2"}, {".ply", "plyb"}, {".obj", "obj"}, {".stl", "stlb"}};
    const auto fmt_it = kFormats.find(file.extension().string());
    if (fmt_it == kFormats.end()) {
        throw GeometryError(fmt::format("{}: unsupported export format (use .glb, .gltf, .ply, .obj or .stl)",
                                        file.string()));
    }
    const bool y_up = fmt_it->second.starts_with("gltf") || fmt_it->second.starts_with("glb");
    // assimp owns what an aiScene points to and frees it with delete/delete[].
    auto ai = std::make_unique<aiScene>();
    ai->mRootNode = new aiNode(scene.name);
    ai->mMaterials = new aiMaterial* [1] { new aiMaterial() };
    ai->mNumMaterials = 1;
    std::vector<const SceneObject*> objects;
    for (const auto& o : scene.objects) {
        if (!o.mesh.empty()) {
            objects.push_back(&o);
        }
    }
    ai->mNumMeshes = static_cast<unsigned>(objects.size());
    ai->mMeshes = new aiMesh*[objects.size()];
    ai->mRootNode->mNumChildren = static_cast<unsigned>(objects.size());
    ai->mRootNode->mChildren = new aiNode*[objects.size()];
    for (std::size_t i = 0; i < objects.size(); ++i) {
        const TriangleMesh& m = objects[i]->mesh;
        auto* mesh = new aiMesh();
        mesh->mName = objects[i]->id;
        mesh->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
        mesh->mMaterialIndex = 0;
        mesh->mNumVertices = static_cast<unsigned>(m.vertices.size());
        mesh->mVertices = new aiVector3D[m.vertices.size()];
        for (std::size_t v = 0; v < m.vertices.size(); ++v) {
            // glTF is +Y up by specification: (x, y, z) ↦ (x, z, -y); the other formats keep z-up.
            const Eigen::Vector3d& p = m.vertices[v];
            const Eigen::Vector3d q = y_up ? Eigen::Vector3d(p.x(), p.z(), -p.y()) : p;
            mesh->mVertices[v] = aiVector3D(static_cast<ai_real>(q.x()), static_cast<ai_real>(q.y()),
                                            static_cast<ai_real>(q.z()));
        }
        mesh->mNumFaces = static_cast<unsigned>(m.faces.size());
        mesh->mFaces = new aiFace[m.faces.size()];
        for (std::size_t f = 0; f < m.faces.size(); ++f) {
            mesh->mFaces[f].mNumIndices = 3;
            mesh->mFaces[f].mIndices =
                new unsigned[3]{static_cast<unsigned>(m.faces[f][0]), static_cast<unsigned>(m.faces[f][1]),
                                static_cast<unsigned>(m.faces[f][2])};
        }
        ai->mMeshes[i] = mesh;
        auto* node = new aiNode(objects[i]->id);
        node->mParent = ai->mRootNode;
        node->mNumMeshes = 1;
        node->mMeshes = new unsigned[1]{static_cast<unsigned>(i)};
        ai->mRootNode->mChildren[i] = node;
    }
    Assimp::Exporter exporter;
    if (exporter.Export(ai.get(), fmt_it->second, file.string()) != AI_SUCCESS) {
        throw GeometryError(fmt::format("{}: export failed ({})", file.string(), exporter.GetErrorString()));
    }
}

} // namespace inhabit::geometry
