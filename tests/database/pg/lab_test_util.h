#pragma once
// Helpers of the lab-store tests: run the nfbench binary (NF_NFBENCH) and read what it printed.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "../store_test_util.h"

namespace nf::db::testing {

inline std::string readText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Outcome {
  int code = -1;
  std::string out;
  std::string err;
};

// Runs the nfbench binary with `args`; stdout and stderr go to files in `dir`.
inline Outcome nfbench(const ScratchDir& dir, const std::vector<std::string>& args) {
  static int n = 0;
  const std::string out = dir.file("out" + std::to_string(n)), err = dir.file("err" + std::to_string(n));
  ++n;
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (!std::freopen(out.c_str(), "w", stdout) || !std::freopen(err.c_str(), "w", stderr)) ::_exit(126);
    std::vector<char*> argv{const_cast<char*>(NF_NFBENCH)};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(NF_NFBENCH, argv.data());
    ::_exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status), readText(out), readText(err)};
}

inline std::size_t lines(const std::string& text) {
  std::size_t n = 0;
  for (char c : text) n += c == '\n';
  return n;
}

}  // namespace nf::db::testing
