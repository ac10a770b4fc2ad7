#include <inhabit/geometry/scene.hpp>

#include <array>
#include <utility>

namespace inhabit::geometry {

namespace {
constexpr std::array<std::pair<Category, std::string_view>, 11> kNames{{
    {Category::chair, "chair"},
    {Category::armchair, "armchair"},
    {Category::stool, "stool"},
    {Category::sofa, "sofa"},
    {Category::bench, "bench"},
    {Category::bed, "bed"},
    {Category::table, "table"},
    {Category::desk, "desk"},
    {Category::shelf, "shelf"},
    {Category::other, "other"},
    {Category::room, "room"},
}};
} // namespace

std::string_view to_string(Category c)
{
    for (const auto& [cat, name] : kNames) {
        if (cat == c) {
            return name;
        }
    }
    return "other";
}

std::optional<Category> category_from_string(std::string_view name)
{
    for (const auto& [cat, n] : kNames) {
        if (n == name) {
            return cat;
        }
    }
    return std::nullopt;
}

bool default_interactable(Category c)
{
    switch (c) {
    case Category::chair:
    case Category::armchair:
    case Category::stool:
    case Category::sofa:
    case Category::bench:
    case Category::bed:
        return true;
    default:
        return false;
    }
}

AABB Scene::bounds() const
{
    AABB b;
    for (const auto& o : objects) {
        b.extend(o.mesh.bounds());
    }
    for (const auto& poly : floor) {
        for (const auto& p : poly) {
            b.extend(Eigen::Vector3d(p.x(), p.y(), 0.0));
        }
    }
    return b;
}

const SceneObject* Scene::find(std::string_view id) const
{
    for (const auto& o : objects) {
        if (o.id == id) {
            return &o;
        }
    }
    return nullptr;
}

std::size_t Scene::num_triangles() const
{
    std::size_t n = 0;
    for (const auto& o : objects) {
        n += o.mesh.num_triangles();
    }
    return n;
}

} // namespace inhabit::geometry
