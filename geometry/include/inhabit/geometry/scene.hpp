#pragma once
// A scene: objects with ids, categories and world-space triangle meshes (z-up, metres, floor z = 0),
// and the floor outline people can stand on.
#include <inhabit/geometry/mesh.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace inhabit::geometry {

enum class Category { chair, armchair, stool, sofa, bench, bed, table, desk, shelf, other, room };

std::string_view to_string(Category c);
/// Parses a category name ("chair", "l_sofa" is not one: an L-sofa is a sofa); nullopt if unknown.
std::optional<Category> category_from_string(std::string_view name);
/// Categories a person can sit or lie on by default.
bool default_interactable(Category c);

struct SceneObject {
    std::string id;
    Category category = Category::other;
    bool interactable = false;
    Eigen::Isometry3d transform = Eigen::Isometry3d::Identity(); // object → world, as placed
    TriangleMesh mesh;                                           // world coordinates
    std::string source;                                          // file or generator it came from
};

/// A simple polygon, counter-clockwise, in the floor plane [m].
using Polygon2 = std::vector<Eigen::Vector2d>;

struct Scene {
    std::string name;
    std::vector<SceneObject> objects;
    /// Floor outlines (outer boundaries; several for separate rooms). Empty: the navmesh builder
    /// takes the upward-facing triangles at floor height of "room" objects, or else the objects'
    /// bounds plus a margin.
    std::vector<Polygon2> floor;

    AABB bounds() const;
    const SceneObject* find(std::string_view id) const;
    std::size_t num_triangles() const;
};

} // namespace inhabit::geometry
