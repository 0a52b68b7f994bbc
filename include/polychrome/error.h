// polychrome — the errors the library throws. Input is checked where it enters;
// the CLI maps these to exit codes, the server to HTTP status codes.
#pragma once

#include <stdexcept>
#include <string>

namespace polychrome {

/// Bad input data (a mesh, a scribble file, a request body). what() is one line:
/// "<file>: <place>: <problem>", place being a line, an element or a field.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  InputError(const std::string& file, const std::string& place, const std::string& problem)
      : std::runtime_error(file + (place.empty() ? "" : ": " + place) + ": " + problem) {}
};

/// A numerical failure (a factorization, non-finite values) on input that passed every check:
/// an internal error, never the user's fault (the CLI exits 3, the server answers 500). The
/// default methods build positive definite systems by construction, so on them it means a bug.
class SolverError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An output could not be written.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace polychrome
