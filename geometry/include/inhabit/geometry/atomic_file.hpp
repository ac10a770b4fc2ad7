#pragma once
// Writing a file so that readers see the old one or the new one, never half of one: the bytes go
// to a temporary file beside it, which is then renamed into place.
#include <filesystem>
#include <functional>
#include <ostream>
#include <string_view>

namespace inhabit::geometry {

/// Calls `write` on a binary stream to a temporary file next to `file`, then renames it over
/// `file`. Throws GeometryError ("cannot write <what> …" / "cannot move <what> into place …") and
/// leaves no temporary file behind if either step fails.
void write_atomically(const std::filesystem::path& file, std::string_view what,
                      const std::function<void(std::ostream&)>& write);

} // namespace inhabit::geometry
