// polychrome CLI — the border cut's options, the same for colorize and serve.
#pragma once

#include <CLI/CLI.hpp>

#include "polychrome/propagation/label_refinement.h"

namespace polychrome::cli {

/// --cut-keep-corrected, --cut-keep-corrections, --cut-stroke-guard; a value left unset
/// (negative) keeps RefinementOptions' default.
struct CutArgs {
  int keep_corrected = -1, keep_corrections = -1;
  double stroke_guard = -1;

  void add_to(CLI::App& sub) {
    sub.add_option("--cut-keep-corrected", keep_corrected,
                   "1: the border cut leaves the borders of a label drawn with more than one "
                   "stroke as propagated (README, \"Strokes a user needs\"); 0 (default): it cuts them too")
        ->check(CLI::Range(0, 1));
    sub.add_option("--cut-keep-corrections", keep_corrections,
                   "Corrections in the border cut (a stroke of a label drawn more than once, sharing a region "
                   "of that label with another of its strokes, whose own vertices the solve without it labels "
                   "otherwise while its region stands without it: one leave-one-out update per such stroke): "
                   "2 (default): the band faces of the whole corrected region keep their propagated label; 1: "
                   "only those nearest the correction do; 0: they are cut too (README, \"Strokes a user needs\")")
        ->check(CLI::Range(0, 2));
    sub.add_option("--cut-stroke-guard", stroke_guard,
                   "Faces within this × sqrt(mesh area) of a stroke, labeled as the stroke, are kept by the "
                   "border cut (README, \"Strokes a user needs\"); 0 off")
        ->check(CLI::NonNegativeNumber);
  }

  void apply(RefinementOptions& r) const {
    if (stroke_guard >= 0) r.stroke_guard = stroke_guard;
    if (keep_corrected >= 0) r.keep_corrected_pairs = keep_corrected != 0;
    if (keep_corrections >= 0) r.keep_corrections = static_cast<RefinementOptions::Corrections>(keep_corrections);
  }
};

}  // namespace polychrome::cli
