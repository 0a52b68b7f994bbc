// polychrome CLI — every sub-command registers itself from its own file.
#pragma once

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace polychrome::cli {

/// Exit codes other tools rely on: 1 the user's input is bad, 2 the command line is, 3 polychrome
/// itself failed on valid input (a SolverError: a bug to report, never the user's fault).
enum Exit { kOk = 0, kBadInput = 1, kUsage = 2, kInternal = 3 };

/// Bad usage found after parsing (exit 2, message printed with a pointer to --help).
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Options every sub-command shares.
struct Common {
  bool quiet = false;
};
Common& common();

/// A sub-command: `setup` adds its options to `sub` and returns the function that runs it.
struct Command {
  std::string name;
  std::string help;
  std::function<std::function<int()>(CLI::App& sub)> setup;
  int order = 0;
};
std::vector<Command>& registry();
struct Register {
  explicit Register(Command c) { registry().push_back(std::move(c)); }
};

/// One warning line on stderr ("polychrome: warning: ...") unless --quiet.
void warn(const std::string& message);

}  // namespace polychrome::cli
