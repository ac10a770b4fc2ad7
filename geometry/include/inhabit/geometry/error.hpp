#pragma once
// Errors at the geometry module's border: every message names the input and the problem.
#include <stdexcept>
#include <string>

namespace inhabit::geometry {

class GeometryError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

} // namespace inhabit::geometry
