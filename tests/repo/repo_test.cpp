// The repository keeps its promises: the Dockerfile only calls scripts that exist (and that CI
// runs), and .ci/run runs exactly the README's test command.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace {

std::string read(const fs::path& p)
{
    std::ifstream in(p);
    EXPECT_TRUE(in.good()) << "cannot read " << p;
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

const fs::path kRoot = INHABIT_SOURCE_DIR;

TEST(Repo, DockerfileOnlyCallsScriptsThatExist)
{
    const std::string dockerfile = read(kRoot / "docker/Dockerfile");
    // Every word that names a shell script (no std::regex: GCC 12 warns inside it under ASan).
    int found = 0;
    std::istringstream words(dockerfile);
    for (std::string w; words >> w;) {
        if (w.size() > 3 && w.ends_with(".sh")) {
            EXPECT_TRUE(fs::exists(kRoot / w)) << "Dockerfile references " << w << ", which does not exist";
            ++found;
        }
    }
    EXPECT_GE(found, 1) << "the Dockerfile should install through docker/install-deps.sh";
    EXPECT_NE(dockerfile.find("docker/install-deps.sh"), std::string::npos);
    // The build stage runs the same preset the README's main-job command uses.
    EXPECT_NE(dockerfile.find("cmake --workflow --preset release"), std::string::npos);
    EXPECT_NE(read(kRoot / "README.md").find("cmake --workflow --preset release"), std::string::npos);
    for (const char* f :
         {"docker/fastdds-udp.xml", "docker/fastdds-shm.xml", "docker/compose.yaml", ".dockerignore"}) {
        EXPECT_TRUE(fs::exists(kRoot / f)) << f;
    }
}

TEST(Repo, CiRunsExactlyTheReadmeTestCommand)
{
    const std::string readme = read(kRoot / "README.md");
    const std::string ci = read(kRoot / ".ci/run");
    // The README's test command is the line of a shell block that runs the ci workflow.
    std::string command;
    std::istringstream lines(readme);
    for (std::string line; std::getline(lines, line);) {
        if (line.find("cmake --workflow --preset ci") != std::string::npos && !line.starts_with("|")) {
            command = line;
        }
    }
    ASSERT_FALSE(command.empty()) << "README has no test command";
    EXPECT_NE(ci.find(command), std::string::npos)
        << ".ci/run does not run the README's test command: " << command;
    // And CI's script uses the same install script as everything else.
    EXPECT_NE(ci.find("docker/install-deps.sh"), std::string::npos);
}

} // namespace
