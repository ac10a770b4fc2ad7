// Fuzz target for the scene loader and the navmesh builder. Two input kinds, chosen by byte 0:
//   even: the rest is a mesh file (extension by byte 1: obj, ply, stl, off, glb) → load → navmesh;
//   odd:  the rest is triangles, 9 signed bytes each (x, y in 1/16 m, z in 1/64 m) → navmesh.
// Then a few path queries between points taken from the input. A GeometryError is the expected
// answer to bad input; anything else (another exception, a crash, a sanitizer report) is a bug.
//
// With -DINHABIT_FUZZ=ON (clang) this links libFuzzer:
//   build/fuzz/bin/inhabit-fuzz-navmesh -max_len=4096 -max_total_time=600
// Without it, main() replays deterministic pseudo-random inputs, so ctest runs the same code.
#include <inhabit/geometry/error.hpp>
#include <inhabit/geometry/navmesh.hpp>
#include <inhabit/geometry/path.hpp>
#include <inhabit/geometry/scene_io.hpp>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <unistd.h>
#include <vector>

namespace ig = inhabit::geometry;

namespace {

void run_queries(const ig::Navmesh& mesh, const std::uint8_t* data, std::size_t size)
{
    ig::PathQuery q(mesh);
    for (std::size_t i = 0; i + 4 <= size && i < 64; i += 4) {
        const Eigen::Vector2d s(static_cast<std::int8_t>(data[i]) / 16.0,
                                static_cast<std::int8_t>(data[i + 1]) / 16.0);
        const Eigen::Vector2d g(static_cast<std::int8_t>(data[i + 2]) / 16.0,
                                static_cast<std::int8_t>(data[i + 3]) / 16.0);
        const ig::PathResult r = q.find(s, g, {1.0, 4.0});
        if (r.found() && (r.waypoints.size() < 2 || !(r.length >= (r.goal - r.start).norm() - 1e-6))) {
            std::fprintf(stderr, "path property violated: (%g, %g) -> (%g, %g), %zu waypoints, length %g\n",
                         r.start.x(), r.start.y(), r.goal.x(), r.goal.y(), r.waypoints.size(), r.length);
            std::abort();
        }
    }
}

void one_input(const std::uint8_t* data, std::size_t size)
{
    if (size < 2) {
        return;
    }
    ig::Scene scene;
    scene.name = "fuzz";
    ig::NavmeshConfig cfg;
    cfg.agent_radius = 0.02 * (data[1] % 16);
    if (data[0] % 2 == 0) {
        static const char* kExt[] = {".obj", ".ply", ".stl", ".off", ".glb"};
        const std::filesystem::path file = std::filesystem::temp_directory_path() /
                                           ("inhabit_fuzz_" + std::to_string(getpid()) + kExt[data[1] % 5]);
        std::ofstream(file, std::ios::binary)
            .write(reinterpret_cast<const char*>(data + 2), static_cast<std::streamsize>(size - 2));
        ig::SceneObject o;
        o.id = "loaded";
        try {
            o.mesh = ig::load_mesh_file(file).mesh;
        } catch (const ig::GeometryError&) {
            std::filesystem::remove(file);
            return;
        }
        std::filesystem::remove(file);
        scene.objects.push_back(std::move(o));
    } else {
        ig::SceneObject o;
        o.id = "triangles";
        for (std::size_t i = 2; i + 9 <= size && o.mesh.faces.size() < 256; i += 9) {
            const int base = static_cast<int>(o.mesh.vertices.size());
            for (int k = 0; k < 3; ++k) {
                const std::uint8_t* v = data + i + 3 * k;
                o.mesh.vertices.emplace_back(static_cast<std::int8_t>(v[0]) / 16.0,
                                             static_cast<std::int8_t>(v[1]) / 16.0, v[2] / 64.0);
            }
            o.mesh.faces.emplace_back(base, base + 1, base + 2);
        }
        scene.objects.push_back(std::move(o));
    }
    try {
        const ig::Navmesh mesh = ig::build_navmesh(scene, cfg);
        run_queries(mesh, data, size);
    } catch (const ig::GeometryError&) {
    }
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    one_input(data, size);
    return 0;
}

#ifndef INHABIT_LIBFUZZER
// Replay: deterministic inputs of both kinds, some of them valid OBJ text, so every ctest run
// exercises the target the fuzzer drives.
int main(int argc, char** argv)
{
    const int count = argc > 1 ? std::atoi(argv[1]) : 300;
    std::mt19937_64 rng(2024);
    int done = 0;
    for (int n = 0; n < count; ++n, ++done) {
        std::vector<std::uint8_t> in(2 + rng() % 600);
        for (auto& b : in) {
            b = static_cast<std::uint8_t>(rng());
        }
        if (n % 3 == 0) { // a plausible OBJ with random numbers, to get past the parser
            std::string obj;
            const int nv = 3 + static_cast<int>(rng() % 12);
            for (int v = 0; v < nv; ++v) {
                obj += "v " + std::to_string(static_cast<int>(rng() % 80) / 10.0 - 4.0) + " " +
                       std::to_string(static_cast<int>(rng() % 80) / 10.0 - 4.0) + " " +
                       std::to_string(static_cast<int>(rng() % 30) / 10.0) + "\n";
            }
            for (int f = 0; f < nv; ++f) {
                obj += "f " + std::to_string(1 + rng() % nv) + " " + std::to_string(1 + rng() % nv) + " " +
                       std::to_string(1 + rng() % nv) + "\n";
            }
            in.assign({0, 0});
            in.insert(in.end(), obj.begin(), obj.end());
        }
        one_input(in.data(), in.size());
    }
    std::printf("replayed %d fuzz inputs without a crash\n", done);
    return 0;
}
#endif
