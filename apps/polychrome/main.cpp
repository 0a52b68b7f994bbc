// polychrome — colorize a 3D mesh from a few color scribbles (Leifman & Tal 2012).
#include <algorithm>
#include <cstdio>
#include <iostream>

#include "command.h"
#include "polychrome/allocator.h"
#include "polychrome/error.h"

namespace polychrome::cli {

Common& common() {
  static Common c;
  return c;
}
std::vector<Command>& registry() {
  static std::vector<Command> r;
  return r;
}
void warn(const std::string& message) {
  if (!common().quiet) std::cerr << "polychrome: warning: " << message << "\n";
}

}  // namespace polychrome::cli

int main(int argc, char** argv) {
  using namespace polychrome;
  using namespace polychrome::cli;
  keep_freed_memory();
  CLI::App app{
      "polychrome — colorize a 3D mesh from a few color scribbles (Leifman & Tal, \"Mesh Colorization\", 2012).\n"
      "Exit status: 0 success, 1 bad input (one line on stderr names the file and the problem), 2 bad usage, 3 "
      "internal error (a bug: please report it with the input files).",
      "polychrome"};
  app.set_version_flag("--version", "polychrome 0.1.0");
  app.require_subcommand(1);
  app.add_flag("-q,--quiet", common().quiet, "No progress or warnings on stderr");
  auto& cmds = registry();
  std::stable_sort(cmds.begin(), cmds.end(), [](const Command& a, const Command& b) { return a.order < b.order; });
  std::vector<std::pair<CLI::App*, std::function<int()>>> runners;
  for (auto& c : cmds) {
    CLI::App* sub = app.add_subcommand(c.name, c.help);
    sub->add_flag("-q,--quiet", common().quiet, "No progress or warnings on stderr");
    runners.emplace_back(sub, c.setup(*sub));
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    int code = app.exit(e);
    return code == 0 ? kOk : kUsage;
  }
  try {
    for (auto& [sub, run] : runners)
      if (sub->parsed()) return run();
  } catch (const UsageError& e) {
    std::cerr << "polychrome: " << e.what() << "\nRun with --help for more information.\n";
    return kUsage;
  } catch (const InputError& e) {
    std::cerr << "polychrome: " << e.what() << "\n";
    return kBadInput;
  } catch (const SolverError& e) {
    std::cerr << "polychrome: internal error: " << e.what()
              << " (not a fault of the input; with the default weights a bug in polychrome: please report it with the input files)\n";
    return kInternal;
  } catch (const OutputError& e) {
    std::cerr << "polychrome: " << e.what() << "\n";
    return kBadInput;
  } catch (const std::bad_alloc&) {
    std::cerr << "polychrome: out of memory: the mesh is too large for this machine\n";
    return kBadInput;
  } catch (const std::exception& e) {
    std::cerr << "polychrome: error: " << e.what() << "\n";
    return kBadInput;
  }
  return kUsage;
}
