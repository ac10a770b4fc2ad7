#pragma once
// Internal: the seeded random numbers of the generators. Doubles are built from raw 64-bit draws
// (not std::uniform_real_distribution, whose output differs between standard libraries), so a
// seed reproduces a scene on every platform.
#include <cstdint>
#include <random>

namespace inhabit::geometry::detail {

class Rng {
public:
    explicit Rng(std::uint64_t seed) : engine_(seed) {}
    double uniform(double lo, double hi)
    {
        return lo + (hi - lo) * static_cast<double>(engine_() >> 11) * 0x1.0p-53;
    }
    int integer(int lo, int hi)
    {
        return lo + static_cast<int>(engine_() % static_cast<std::uint64_t>(hi - lo + 1));
    }
    std::uint64_t next() { return engine_(); }

private:
    std::mt19937_64 engine_;
};

} // namespace inhabit::geometry::detail
