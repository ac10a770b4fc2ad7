#include <inhabit/geometry/assets.hpp>
#include <inhabit/geometry/error.hpp>

#include <fmt/format.h>

#include <cctype>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

namespace inhabit::geometry {

namespace fs = std::filesystem;

namespace {

std::vector<std::string> split_tabs(const std::string& line)
{
    std::vector<std::string> out;
    std::string cell;
    std::istringstream in(line);
    while (std::getline(in, cell, '\t')) {
        out.push_back(cell);
    }
    return out;
}

/// The first number in a cell ("~0.7 (bed 3.0 long -> 2.1 m)" → 0.7), or 0 when there is none.
double first_number(const std::string& cell)
{
    for (std::size_t i = 0; i < cell.size(); ++i) {
        if (std::isdigit(static_cast<unsigned char>(cell[i])) != 0) {
            return std::strtod(cell.c_str() + i, nullptr);
        }
    }
    return 0.0;
}

} // namespace

std::vector<const Asset*> AssetIndex::of(Category c) const
{
    std::vector<const Asset*> out;
    for (const auto& a : assets) {
        if (a.category == c) {
            out.push_back(&a);
        }
    }
    return out;
}

AssetIndex load_asset_index(const fs::path& folder)
{
    const fs::path index = folder / "INDEX.tsv";
    std::ifstream in(index);
    if (!in) {
        throw GeometryError(fmt::format("{}: cannot open the asset index", index.string()));
    }
    std::string line;
    std::getline(in, line);
    const std::vector<std::string> header = split_tabs(line);
    std::map<std::string, std::size_t> col;
    for (std::size_t i = 0; i < header.size(); ++i) {
        col[header[i]] = i;
    }
    for (const char* needed : {"file", "category", "up_axis", "scale_to_metres"}) {
        if (col.count(needed) == 0) {
            throw GeometryError(fmt::format("{}: the header has no \"{}\" column", index.string(), needed));
        }
    }
    AssetIndex out;
    while (std::getline(in, line)) {
        if (line.empty()) {
            continue;
        }
        const std::vector<std::string> cells = split_tabs(line);
        auto cell = [&](const char* name) {
            const std::size_t i = col.at(name);
            return i < cells.size() ? cells[i] : std::string();
        };
        Asset a;
        a.file = folder / cell("file");
        const auto category = category_from_string(cell("category"));
        a.scale = first_number(cell("scale_to_metres"));
        const std::string up = cell("up_axis");
        a.up = (!up.empty() && (up[0] == 'Z' || up[0] == 'z')) ? UpAxis::z : UpAxis::y;
        if (!category || !(a.scale > 0.0) || !fs::exists(a.file)) {
            ++out.rows_skipped;
            continue;
        }
        a.category = *category;
        out.assets.push_back(std::move(a));
    }
    return out;
}

} // namespace inhabit::geometry
