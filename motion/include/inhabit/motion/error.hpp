#pragma once
// Errors at the motion module's border: every message names the input and the problem.
#include <stdexcept>

namespace inhabit::motion {

class MotionError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

} // namespace inhabit::motion
