// polychrome — progress reporting for long stages.
#pragma once

#include <functional>
#include <string>

namespace polychrome {

/// Called with a stage name and the fraction done in [0, 1]. Must be cheap and thread-safe.
using ProgressCallback = std::function<void(const std::string& stage, double fraction)>;

/// A progress callback that draws "stage  42%" on stderr for stages that last over a second,
/// or nothing when quiet. Safe to call from several threads.
ProgressCallback stderr_progress(bool quiet);

}  // namespace polychrome
