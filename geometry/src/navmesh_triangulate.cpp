// Navmesh stage 4: constrained Delaunay triangulation of the free floor (Epick, exact predicates).
// CGAL 5.5 has no domain-marking helper, so the faces inside the polygons are found by the
// nesting-level flood fill: start outside at level 0 and add one at each constrained edge crossed;
// odd levels are inside (outer boundary at 1, holes at 2, islands inside holes at 3, ...).
#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <deque>
#include <list>

#include "navmesh_stages.hpp"

namespace inhabit::geometry::detail {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
struct FaceInfo {
    int nesting_level = -1;
    bool in_domain() const { return nesting_level % 2 == 1; }
};
using Vb = CGAL::Triangulation_vertex_base_with_info_2<int, K>;
using Fbb = CGAL::Triangulation_face_base_with_info_2<FaceInfo, K>;
using Fb = CGAL::Constrained_triangulation_face_base_2<K, Fbb>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using CDT = CGAL::Constrained_Delaunay_triangulation_2<K, Tds, CGAL::Exact_predicates_tag>;

void flood(CDT& cdt, CDT::Face_handle start, int level, std::list<CDT::Edge>& border)
{
    if (start->info().nesting_level != -1) {
        return;
    }
    std::deque<CDT::Face_handle> queue{start};
    while (!queue.empty()) {
        const CDT::Face_handle fh = queue.front();
        queue.pop_front();
        if (fh->info().nesting_level != -1) {
            continue;
        }
        fh->info().nesting_level = level;
        for (int i = 0; i < 3; ++i) {
            const CDT::Face_handle n = fh->neighbor(i);
            if (n->info().nesting_level == -1) {
                if (cdt.is_constrained(CDT::Edge(fh, i))) {
                    border.emplace_back(fh, i);
                } else {
                    queue.push_back(n);
                }
            }
        }
    }
}

void mark_domains(CDT& cdt)
{
    std::list<CDT::Edge> border;
    flood(cdt, cdt.infinite_face(), 0, border);
    while (!border.empty()) {
        const CDT::Edge e = border.front();
        border.pop_front();
        const CDT::Face_handle n = e.first->neighbor(e.second);
        if (n->info().nesting_level == -1) {
            flood(cdt, n, e.first->info().nesting_level + 1, border);
        }
    }
}

void insert_ring(CDT& cdt, const Polygon2& ring)
{
    if (ring.size() < 3) {
        return;
    }
    std::vector<CDT::Vertex_handle> vh;
    vh.reserve(ring.size());
    for (const auto& p : ring) {
        vh.push_back(cdt.insert(K::Point_2(p.x(), p.y())));
    }
    for (std::size_t i = 0; i < vh.size(); ++i) {
        const auto& a = vh[i];
        const auto& b = vh[(i + 1) % vh.size()];
        if (a != b) {
            cdt.insert_constraint(a, b);
        }
    }
}

} // namespace

void triangulate_free_space(const std::vector<PolygonWithHoles2>& regions,
                            std::vector<Eigen::Vector2d>& vertices,
                            std::vector<std::array<int, 3>>& triangles)
{
    vertices.clear();
    triangles.clear();
    CDT cdt;
    for (const auto& r : regions) {
        insert_ring(cdt, r.outer);
        for (const auto& h : r.holes) {
            insert_ring(cdt, h);
        }
    }
    if (cdt.dimension() < 2) {
        return;
    }
    mark_domains(cdt);
    for (auto v = cdt.finite_vertices_begin(); v != cdt.finite_vertices_end(); ++v) {
        v->info() = -1;
    }
    for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
        if (!f->info().in_domain()) {
            continue;
        }
        std::array<int, 3> tri{};
        for (int k = 0; k < 3; ++k) {
            const CDT::Vertex_handle v = f->vertex(k);
            if (v->info() < 0) {
                v->info() = static_cast<int>(vertices.size());
                vertices.emplace_back(v->point().x(), v->point().y());
            }
            tri[static_cast<std::size_t>(k)] = v->info();
        }
        triangles.push_back(tri);
    }
}

} // namespace inhabit::geometry::detail
