// A process a test starts (hotgauged, a Python stand-in): spawned with the standard streams the
// test sets up and extra environment, and killed (SIGKILL) when the test is done with it, so a
// failing test leaves nothing running; and a forked child that runs a piece of the test itself.
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <functional>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace hotgauge::testsupport {

class ChildProcess {
  public:
    static constexpr int kRunning = -1;
    using Setup = std::function<void(posix_spawn_file_actions_t&)>;

    // stdout to outPath, stderr to errPath (created or truncated).
    static Setup streamsTo(const std::string& outPath, const std::string& errPath) {
        return [outPath, errPath](posix_spawn_file_actions_t& fa) {
            posix_spawn_file_actions_addopen(&fa, 1, outPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
            posix_spawn_file_actions_addopen(&fa, 2, errPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        };
    }

    // argv[0] is the program's path; `env` comes before the test's own environment.
    ChildProcess(const std::vector<std::string>& argv, const Setup& setup,
                 const std::vector<std::string>& env = {}) {
        std::vector<std::string> args(argv);
        std::vector<char*> cargv;
        for (std::string& a : args) cargv.push_back(a.data());
        cargv.push_back(nullptr);
        std::vector<std::string> envs(env);
        for (char** e = environ; *e; ++e) envs.emplace_back(*e);
        std::vector<char*> cenv;
        for (std::string& e : envs) cenv.push_back(e.data());
        cenv.push_back(nullptr);
        posix_spawn_file_actions_t fa;
        posix_spawn_file_actions_init(&fa);
        if (setup) setup(fa);
        EXPECT_EQ(posix_spawn(&pid_, cargv[0], &fa, nullptr, cargv.data(), cenv.data()), 0) << argv[0];
        posix_spawn_file_actions_destroy(&fa);
    }
    ~ChildProcess() { kill(); }
    ChildProcess(const ChildProcess&) = delete;
    ChildProcess& operator=(const ChildProcess&) = delete;

    // The exit code, 1000 + the signal that ended it, or kRunning.
    int poll() {
        int status = 0;
        if (code_ == kRunning && pid_ > 0 && ::waitpid(pid_, &status, WNOHANG) == pid_)
            code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 1000 + WTERMSIG(status);
        return code_;
    }
    [[nodiscard]] bool running() { return poll() == kRunning; }
    // The exit code once it has ended within `seconds`, else kRunning.
    int wait(int seconds) {
        for (int i = 0; i < seconds * 20 && poll() == kRunning; ++i)
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        return poll();
    }
    // SIGTERM, then wait.
    int terminate(int seconds = 60) {
        if (poll() == kRunning) ::kill(pid_, SIGTERM);
        return wait(seconds);
    }
    void signal(int sig) {
        if (poll() == kRunning) ::kill(pid_, sig);
    }
    void kill() {
        if (pid_ > 0 && poll() == kRunning) {
            ::kill(pid_, SIGKILL);
            ::waitpid(pid_, nullptr, 0);
            code_ = 1000 + SIGKILL;
        }
    }
    [[nodiscard]] pid_t pid() const { return pid_; }

  private:
    pid_t pid_ = -1;
    int code_ = kRunning;
};

// Runs `body` in a forked copy of this process and waits for it: for what a process decides once
// (the journal check of io/log.h, its standard fds). The child exits with what `body` returns; the
// result is that exit code or, as ChildProcess::poll, 1000 + the signal that ended it.
template <typename Body>
int inChild(Body body) {
    std::fflush(nullptr);  // nothing buffered is written twice
    const pid_t pid = ::fork();
    if (pid == 0) ::_exit(body());
    int status = 0;
    if (pid < 0 || ::waitpid(pid, &status, 0) != pid) return -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 1000 + WTERMSIG(status);
}

}  // namespace hotgauge::testsupport
