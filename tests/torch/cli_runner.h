#pragma once
// Runs the built ragrasp executable as a user would, for the CLI tests.
#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

namespace ragrasp::test {

struct CliRun {
  int code = -1;
  std::string output;  // stdout and stderr together
};

// Runs `ragrasp <args>`; the arguments are passed to the shell as written, after `shell` (e.g. "ulimit -f 64;").
inline CliRun run_ragrasp(const std::string& args, const std::string& shell = "") {
  // The policy the executable would otherwise re-execute itself to set.
  const std::string command =
      shell + " OMP_WAIT_POLICY=PASSIVE '" + std::string(RAGRASP_BINARY) + "' " + args + " 2>&1";
  CliRun run;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return run;
  char buffer[4096];
  for (size_t n; (n = fread(buffer, 1, sizeof buffer, pipe)) > 0;) run.output.append(buffer, n);
  const int status = pclose(pipe);
  if (WIFEXITED(status)) run.code = WEXITSTATUS(status);
  return run;
}

inline nlohmann::json read_json_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read");
  return nlohmann::json::parse(in);
}

}  // namespace ragrasp::test
