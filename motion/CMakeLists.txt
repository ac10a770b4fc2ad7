# inhabit_motion: the open body model (skeleton, skinned surface, SSM2 markers), BVH import and
# export, retargeting of CMU clips and the training dataset builder.
inhabit_library(inhabit_motion
  SOURCES
    src/skeleton.cpp
    src/body.cpp
    src/bvh.cpp
    src/retarget.cpp
  DEPS inhabit_geometry Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt)
