#pragma once
// glTF 2.0 export of synthesized motion: one binary .glb with the skinned body (the body model's
// surface bound to the 22-joint skeleton), one animation (pelvis translation, every joint's
// rotation, linear, at the motion's frame rate) and, optionally, the scene's meshes. Opens in
// Blender, Unity, Unreal and three.js. Our world is z up; a root node turns it to glTF's y up, so
// the file's nodes keep our coordinates and joint rotations unchanged.
#include <inhabit/geometry/scene.hpp>
#include <inhabit/motion/body.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace inhabit::motion {

struct GltfOptions {
    const geometry::Scene* scene = nullptr; ///< its objects as static meshes (rooms, furniture)
    std::string name = "inhabit";           ///< the animation's and the body's name
};

/// The .glb bytes. Throws MotionError for an empty motion or a non-positive frame rate.
std::vector<std::uint8_t> motion_glb(const BodyModel& body, const Motion& motion,
                                     const GltfOptions& options = {});
/// Writes it atomically; throws MotionError naming the file when it cannot be written.
void write_motion_glb(const std::filesystem::path& file, const BodyModel& body, const Motion& motion,
                      const GltfOptions& options = {});

} // namespace inhabit::motion
