# inhabit_motion: the open body model (skeleton, skinned surface, SSM2 markers), BVH import and
# export, retargeting of CMU clips and the training dataset builder.
inhabit_library(inhabit_motion
  SOURCES
    src/skeleton.cpp
    src/body.cpp
    src/bvh.cpp
    src/retarget.cpp
    src/dataset.cpp
    src/primitive_net.cpp
    src/primitives.cpp
    src/foot_lock.cpp
    src/topdown.cpp
    src/gltf.cpp
    src/goal_body.cpp
    src/interaction.cpp
    src/policy.cpp
    src/locomotion.cpp
    src/ppo_rollout.cpp
    src/locomotion_train.cpp
    src/interaction_train.cpp
    src/interaction_search.cpp
    src/sequence.cpp
    src/interaction_eval.cpp
    src/locomotion_eval.cpp
  DEPS inhabit_geometry Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt nlohmann_json::nlohmann_json ${TORCH_LIBRARIES})

add_executable(inhabit-dataset tools/dataset_main.cpp)
target_link_libraries(inhabit-dataset PRIVATE inhabit_motion CLI11::CLI11 fmt::fmt)
target_compile_definitions(inhabit-dataset PRIVATE INHABIT_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
inhabit_target_defaults(inhabit-dataset)

add_executable(inhabit-primitives tools/primitives_main.cpp)
target_link_libraries(inhabit-primitives PRIVATE inhabit_motion CLI11::CLI11 fmt::fmt)
inhabit_target_defaults(inhabit-primitives)

add_executable(inhabit-train tools/train_main.cpp)
target_link_libraries(inhabit-train PRIVATE inhabit_motion CLI11::CLI11 fmt::fmt)
inhabit_target_defaults(inhabit-train)

add_executable(inhabit-eval tools/eval_main.cpp)
target_link_libraries(inhabit-eval PRIVATE inhabit_motion CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)
inhabit_target_defaults(inhabit-eval)
