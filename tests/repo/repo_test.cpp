// The repository keeps its promises: the Dockerfile only calls scripts that exist (and that CI
// runs), and .ci/run runs exactly the README's test command.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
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
    const std::regex script(R"(([A-Za-z0-9_./-]+\.sh))");
    int found = 0;
    for (auto it = std::sregex_iterator(dockerfile.begin(), dockerfile.end(), script);
         it != std::sregex_iterator(); ++it) {
        const fs::path p = kRoot / (*it)[1].str();
        EXPECT_TRUE(fs::exists(p)) << "Dockerfile references " << (*it)[1] << ", which does not exist";
        ++found;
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
    // The README's test command is the fenced line that ends with the ci workflow.
    const std::regex cmd(R"((bash docker/install-deps.sh && cmake --workflow --preset ci))");
    std::smatch m;
    ASSERT_TRUE(std::regex_search(readme, m, cmd)) << "README has no test command";
    EXPECT_NE(ci.find(m[1].str()), std::string::npos) << ".ci/run does not run the README's test command";
    // And CI's script uses the same install script as everything else.
    EXPECT_NE(ci.find("docker/install-deps.sh"), std::string::npos);
}

} // namespace
