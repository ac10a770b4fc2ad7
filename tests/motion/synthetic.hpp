#pragma once
// Mocap the tests make themselves: walks of the canonical body, written as BVH with an INDEX.tsv.
#include <inhabit/motion/bvh.hpp>
#include <inhabit/motion/skeleton.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

namespace inhabit::motion::testing {

/// Forward along `heading` at 1.2 m/s, thighs and a knee swinging, arms down.
inline Motion synthetic_walk(const Skeleton& s, double seconds, double heading, double fps = 120)
{
    using Eigen::Vector3d;
    Motion m;
    m.fps = fps;
    const Eigen::Matrix3d yaw = Eigen::AngleAxisd(heading, Vector3d::UnitZ()).toRotationMatrix();
    for (int f = 0; f < static_cast<int>(seconds * fps); ++f) {
        const double t = f / fps;
        Pose p;
        p.root = yaw * Vector3d(0, 1.2 * t, 0) + Vector3d(1, 2, s.pelvis_height() - 0.02 + 0.02 * std::cos(4 * std::numbers::pi * t));
        p.local[0] = Eigen::Quaterniond(yaw);
        const double swing = 0.4 * std::sin(2 * std::numbers::pi * t);
        p.local[index(Joint::left_hip)] = Eigen::AngleAxisd(swing, Vector3d::UnitX());
        p.local[index(Joint::right_hip)] = Eigen::AngleAxisd(-swing, Vector3d::UnitX());
        p.local[index(Joint::left_knee)] = Eigen::AngleAxisd(-0.3 * (1 + std::sin(2 * std::numbers::pi * t)), Vector3d::UnitX());
        p.local[index(Joint::left_shoulder)] = Eigen::AngleAxisd(-1.2, Vector3d::UnitY());
        p.local[index(Joint::right_shoulder)] = Eigen::AngleAxisd(1.2, Vector3d::UnitY());
        m.frames.push_back(p);
    }
    return m;
}

/// A folder with two walks (subjects 1 and 2) and their INDEX.tsv.
inline void write_walk_folder(const std::filesystem::path& dir)
{
    std::filesystem::create_directories(dir);
    const Skeleton s = Skeleton::from_shape({});
    write_bvh(dir / "a.bvh", motion_to_bvh(s, synthetic_walk(s, 3.0, 0.3)));
    write_bvh(dir / "b.bvh", motion_to_bvh(s, synthetic_walk(s, 2.0, -1.0)));
    std::ofstream(dir / "INDEX.tsv") << "file\tsubject\tdescription\tcategory\ttags\n"
                                     << "a.bvh\t1\twalk\twalk\twalk,turn\n"
                                     << "b.bvh\t2\twalk\twalk\twalk\n";
}

} // namespace inhabit::motion::testing
