#pragma once
// Path finding on a Navmesh: A* over triangles, then string pulling (the funnel algorithm).
#include <inhabit/geometry/navmesh.hpp>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace inhabit::geometry {

struct PathOptions {
    double resample_spacing =
        0.0; ///< [m] > 0: extra waypoints so no segment is longer (the reference uses 1.0)
    double max_snap_distance = 2.0; ///< [m] start/goal farther than this from the mesh is an error
};

enum class PathStatus {
    found,          ///< waypoints go from (snapped) start to (snapped) goal
    unreachable,    ///< goal is in another component; closest_reachable says where the start can get to
    start_off_mesh, ///< no walkable point within max_snap_distance of the start
    goal_off_mesh,  ///< no walkable point within max_snap_distance of the goal
    empty_navmesh,
};

std::string to_string(PathStatus s);

struct PathResult {
    PathStatus status = PathStatus::empty_navmesh;
    std::vector<Eigen::Vector2d> waypoints; ///< includes start and goal; empty unless found
    double length = 0.0;                    ///< [m]
    Eigen::Vector2d start = Eigen::Vector2d::Zero(), goal = Eigen::Vector2d::Zero(); ///< after snapping
    double start_snap_distance = 0.0, goal_snap_distance = 0.0;                      ///< [m]
    Eigen::Vector2d closest_reachable = Eigen::Vector2d::Zero();                     ///< set when unreachable
    std::string message; ///< for a user, when not found
    bool found() const { return status == PathStatus::found; }
};

/// Holds the scratch memory of A*; cheap to create, not thread-safe: use one per thread.
class PathQuery {
public:
    explicit PathQuery(const Navmesh& navmesh) : mesh_(navmesh) {}
    PathResult find(const Eigen::Vector2d& start, const Eigen::Vector2d& goal,
                    const PathOptions& options = {});

private:
    bool astar(int start_tri, int goal_tri, const Eigen::Vector2d& start, const Eigen::Vector2d& goal);
    void funnel(const Eigen::Vector2d& start, const Eigen::Vector2d& goal, std::vector<Eigen::Vector2d>& out);

    const Navmesh& mesh_;
    std::vector<double> g_;
    std::vector<int> parent_;
    std::vector<Eigen::Vector2d> entry_;
    std::vector<std::uint32_t> visit_stamp_;
    std::uint32_t stamp_ = 0;
    std::vector<int> corridor_;
    std::vector<std::pair<double, int>> open_;    // A* heap: f, triangle
    std::vector<Eigen::Vector2d> rights_, lefts_; // funnel portals
};

/// Inserts points so that no segment is longer than `spacing` (evenly split, as the reference's clip_far).
std::vector<Eigen::Vector2d> resample_path(const std::vector<Eigen::Vector2d>& waypoints, double spacing);
double path_length(const std::vector<Eigen::Vector2d>& waypoints);

} // namespace inhabit::geometry
