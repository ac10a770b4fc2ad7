#pragma once
// Small helpers shared by the command-line tools.
#include <fmt/format.h>

#include <string>

namespace inhabit::tools {

/// "1h05m" or "3m07s".
inline std::string duration(double seconds)
{
    const int t = static_cast<int>(seconds + 0.5);
    return t >= 3600 ? fmt::format("{}h{:02}m", t / 3600, t / 60 % 60)
                     : fmt::format("{}m{:02}s", t / 60, t % 60);
}

} // namespace inhabit::tools
