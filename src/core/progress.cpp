#include "polychrome/progress.h"

#include <chrono>
#include <cstdio>
#include <memory>
#include <mutex>

#include <unistd.h>

namespace polychrome {

namespace {

// Draws "polychrome: <stage> 42%" on stderr, but only once a stage has lasted a second,
// and at most every 100 ms; a finished stage that was shown ends its line.
class StderrProgress {
 public:
  void operator()(const std::string& stage, double fraction) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto now = std::chrono::steady_clock::now();
    if (stage != stage_) {
      finish_line();
      stage_ = stage;
      start_ = now;
      last_ = {};
    }
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    if (elapsed < 1.0 && !shown_) return;
    if (fraction < 1.0 && shown_ && now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    shown_ = true;
    int pct = static_cast<int>(fraction * 100.0 + 0.5);
    pct = pct < 0 ? 0 : (pct > 100 ? 100 : pct);
    if (tty_)
      std::fprintf(stderr, "\rpolychrome: %-24s %3d%%", stage.c_str(), pct);
    else if (fraction >= 1.0 || pct / 25 != last_pct_ / 25)
      std::fprintf(stderr, "polychrome: %s %d%%\n", stage.c_str(), pct);
    last_pct_ = pct;
    if (fraction >= 1.0) finish_line();
    std::fflush(stderr);
  }
  ~StderrProgress() { finish_line(); }

 private:
  void finish_line() {
    if (shown_ && tty_) std::fputc('\n', stderr);
    shown_ = false;
    last_pct_ = -100;
  }
  std::mutex mutex_;
  std::string stage_;
  std::chrono::steady_clock::time_point start_, last_;
  bool shown_ = false;
  int last_pct_ = -100;
  bool tty_ = isatty(2) != 0;
};

}  // namespace

ProgressCallback stderr_progress(bool quiet) {
  if (quiet) return {};
  auto p = std::make_shared<StderrProgress>();
  return [p](const std::string& stage, double fraction) { (*p)(stage, fraction); };
}

}  // namespace polychrome
