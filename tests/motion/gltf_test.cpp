// glTF export: the .glb is well formed, loads back through assimp (an importer we did not write)
// with the skeleton's 22 joints, the skinned body and an animation as long as the motion, and
// the animated pelvis follows the motion.
#include <inhabit/geometry/procedural.hpp>
#include <inhabit/motion/body.hpp>
#include <inhabit/motion/error.hpp>
#include <inhabit/motion/gltf.hpp>
#include <inhabit/motion/locomotion.hpp>

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <set>

namespace im = inhabit::motion;

namespace {

// Two seconds of a body turning on the spot while raising an arm: every joint channel moves.
im::Motion test_motion(const im::Skeleton& s)
{
    im::Motion m;
    m.fps = 40;
    for (int f = 0; f < 81; ++f) {
        const double t = f / m.fps;
        im::Pose p = im::standing_pose(s, 1.0 + 0.5 * t, 2.0, 0.8 * t);
        p.local[static_cast<std::size_t>(im::index(im::Joint::left_shoulder))] =
            Eigen::Quaterniond(Eigen::AngleAxisd(1.2 * t, Eigen::Vector3d::UnitY()));
        m.frames.push_back(p);
    }
    return m;
}

TEST(Gltf, GlbLoadsBackThroughAssimpWithSkeletonSkinAndAnimation)
{
    const im::BodyModel body;
    const im::Motion m = test_motion(body.skeleton());
    const inhabit::geometry::Scene room = inhabit::geometry::generate_room(3);
    const std::vector<std::uint8_t> glb = im::motion_glb(body, m, {&room, "test"});
    ASSERT_GT(glb.size(), 1000u);
    EXPECT_EQ(std::memcmp(glb.data(), "glTF", 4), 0);
    EXPECT_EQ(glb[4], 2); // version
    std::uint32_t length = 0;
    std::memcpy(&length, glb.data() + 8, 4);
    EXPECT_EQ(length, glb.size());

    Assimp::Importer importer;
    const aiScene* scene =
        importer.ReadFileFromMemory(glb.data(), glb.size(), aiProcess_ValidateDataStructure, "glb");
    ASSERT_NE(scene, nullptr) << importer.GetErrorString();
    // Joints by name in the node tree.
    std::set<std::string> names;
    const std::function<void(const aiNode*)> walk = [&](const aiNode* n) {
        names.insert(n->mName.C_Str());
        for (unsigned i = 0; i < n->mNumChildren; ++i) {
            walk(n->mChildren[i]);
        }
    };
    walk(scene->mRootNode);
    for (int j = 0; j < im::kNumJoints; ++j) {
        EXPECT_TRUE(names.count(std::string(im::joint_name(j)))) << im::joint_name(j);
    }
    // The body mesh is skinned to joints of the skeleton, the room's objects are there too.
    int skinned = 0;
    std::set<std::string> bones;
    for (unsigned i = 0; i < scene->mNumMeshes; ++i) {
        const aiMesh* mesh = scene->mMeshes[i];
        if (mesh->mNumBones > 0) {
            ++skinned;
            EXPECT_EQ(mesh->mNumVertices, body.num_vertices());
            for (unsigned b = 0; b < mesh->mNumBones; ++b) {
                bones.insert(mesh->mBones[b]->mName.C_Str());
            }
        }
    }
    EXPECT_EQ(skinned, 1);
    EXPECT_GE(bones.size(), 18u); // every joint that moves some skin
    EXPECT_GE(scene->mNumMeshes, 1 + room.objects.size() - 1);
    // One animation, 2 s long, a channel per joint.
    ASSERT_EQ(scene->mNumAnimations, 1u);
    const aiAnimation* a = scene->mAnimations[0];
    const double ticks = a->mTicksPerSecond > 0 ? a->mTicksPerSecond : 1000.0;
    EXPECT_NEAR(a->mDuration / ticks, m.duration(), 1e-3);
    EXPECT_EQ(a->mNumChannels, static_cast<unsigned>(im::kNumJoints));
    for (unsigned c = 0; c < a->mNumChannels; ++c) {
        const aiNodeAnim* ch = a->mChannels[c];
        if (std::string(ch->mNodeName.C_Str()) == "pelvis") {
            ASSERT_EQ(ch->mNumPositionKeys, m.frames.size());
            const aiVector3D last = ch->mPositionKeys[ch->mNumPositionKeys - 1].mValue;
            EXPECT_NEAR(last.x, m.frames.back().root.x(), 1e-5);
            EXPECT_NEAR(last.y, m.frames.back().root.y(), 1e-5);
            EXPECT_NEAR(last.z, m.frames.back().root.z(), 1e-5);
        }
    }
}

TEST(Gltf, RefusesAnEmptyMotion)
{
    const im::BodyModel body;
    EXPECT_THROW(im::motion_glb(body, im::Motion{}), im::MotionError);
}

} // namespace
