#pragma once
// Test helpers for process-level tests: child processes with their output in a file, and a DDS
// domain id of the test's own (a lock file per id, so tests run in parallel never share one).
#include <chrono>
#include <csignal>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <optional>
#include <spawn.h>
#include <sstream>
#include <string>
#include <sys/file.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

extern char** environ;

namespace inhabit::test {

class Process {
public:
    /// `env`: extra NAME=value entries on top of this process's environment.
    Process(const std::vector<std::string>& args, const std::filesystem::path& log,
            const std::vector<std::string>& env = {})
        : log_(log)
    {
        std::vector<char*> envp;
        for (char** e = environ; *e != nullptr; ++e) {
            envp.push_back(*e);
        }
        for (const auto& e : env) {
            envp.push_back(const_cast<char*>(e.c_str()));
        }
        envp.push_back(nullptr);
        std::vector<char*> argv;
        for (const auto& a : args) {
            argv.push_back(const_cast<char*>(a.c_str()));
        }
        argv.push_back(nullptr);
        posix_spawn_file_actions_t fa;
        posix_spawn_file_actions_init(&fa);
        posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
        posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
        if (posix_spawn(&pid_, argv[0], &fa, nullptr, argv.data(), envp.data()) != 0) {
            pid_ = -1;
        }
        posix_spawn_file_actions_destroy(&fa);
    }
    ~Process()
    {
        if (running()) {
            kill(SIGKILL);
            wait(std::chrono::seconds(5));
        }
    }
    Process(const Process&) = delete;
    Process& operator=(const Process&) = delete;

    bool started() const { return pid_ > 0; }
    pid_t pid() const { return pid_; }
    bool running()
    {
        if (pid_ <= 0 || status_) {
            return false;
        }
        int st = 0;
        if (::waitpid(pid_, &st, WNOHANG) == pid_) {
            status_ = st;
            return false;
        }
        return true;
    }
    void kill(int sig) const
    {
        if (pid_ > 0) {
            ::kill(pid_, sig);
        }
    }
    /// The exit code, or −signal when killed, or nothing on timeout.
    std::optional<int> wait(std::chrono::milliseconds timeout)
    {
        const auto deadline = std::chrono::steady_clock::now() + timeout;
        while (running()) {
            if (std::chrono::steady_clock::now() > deadline) {
                return std::nullopt;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
        if (!status_) {
            return std::nullopt;
        }
        return WIFEXITED(*status_) ? WEXITSTATUS(*status_) : -WTERMSIG(*status_);
    }
    std::string output() const
    {
        std::ifstream in(log_);
        std::stringstream ss;
        ss << in.rdbuf();
        return ss.str();
    }
    /// Waits until the output contains `text`.
    bool wait_for_output(const std::string& text, std::chrono::milliseconds timeout)
    {
        const auto deadline = std::chrono::steady_clock::now() + timeout;
        while (std::chrono::steady_clock::now() < deadline) {
            if (output().find(text) != std::string::npos) {
                return true;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        return false;
    }

private:
    std::filesystem::path log_;
    pid_t pid_ = -1;
    std::optional<int> status_;
};

/// A DDS domain id no other test process holds, for the lifetime of the object.
class Domain {
public:
    Domain()
    {
        for (int d = 100 + static_cast<int>(::getpid() % 100), n = 0; n < 130;
             ++n, d = 100 + (d - 100 + 1) % 130) {
            const std::string file = "/tmp/inhabit-test-domain-" + std::to_string(d) + ".lock";
            fd_ = ::open(file.c_str(), O_CREAT | O_RDWR, 0666);
            if (fd_ >= 0 && ::flock(fd_, LOCK_EX | LOCK_NB) == 0) {
                id_ = d;
                return;
            }
            if (fd_ >= 0) {
                ::close(fd_);
            }
        }
        fd_ = -1;
        id_ = 231;
    }
    ~Domain()
    {
        if (fd_ >= 0) {
            ::close(fd_);
        }
    }
    Domain(const Domain&) = delete;
    Domain& operator=(const Domain&) = delete;
    int id() const { return id_; }
    std::string str() const { return std::to_string(id_); }

private:
    int fd_ = -1;
    int id_ = 0;
};

} // namespace inhabit::test
