#include <inhabit/geometry/atomic_file.hpp>
#include <inhabit/geometry/error.hpp>

#include <fmt/format.h>

#include <fstream>
#include <system_error>
#include <unistd.h>

namespace inhabit::geometry {

void write_atomically(const std::filesystem::path& file, std::string_view what,
                      const std::function<void(std::ostream&)>& write)
{
    // The pid keeps two processes filling the same cache from sharing a temporary file.
    const std::filesystem::path tmp = file.string() + fmt::format(".tmp{}", ::getpid());
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (out) {
            write(out);
        }
        out.close();
        if (!out) {
            std::error_code ignored;
            std::filesystem::remove(tmp, ignored);
            throw GeometryError(fmt::format("cannot write {} '{}'", what, tmp.string()));
        }
    }
    std::error_code ec;
    std::filesystem::rename(tmp, file, ec);
    if (ec) {
        std::error_code ignored;
        std::filesystem::remove(tmp, ignored);
        throw GeometryError(fmt::format("cannot move {} into place at '{}': {}", what, file.string(), ec.message()));
    }
}

} // namespace inhabit::geometry
