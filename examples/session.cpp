// session MESH SCRIBBLES.json — the incremental session: preprocess once, then add a stroke and
// remove it again. Each change is solved from the previous factorization (a small update, not
// a new factorization); removing the stroke gives back the first result.
#include <cstdio>
#include <exception>

#include "polychrome/error.h"
#include "polychrome/io/read_mesh.h"
#include "polychrome/propagation/colorizer.h"
#include "polychrome/scribbles/scribble_constraints.h"
#include "polychrome/scribbles/scribbles_format.h"

namespace pc = polychrome;

namespace {
int differing_labels(const pc::Coloring& a, const pc::Coloring& b) {
  int n = 0;
  for (size_t v = 0; v < a.vertex_labels.size(); ++v) n += a.vertex_labels[v] != b.vertex_labels[v];
  return n;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: session MESH SCRIBBLES.json\n");
    return 2;
  }
  try {
    const pc::Mesh mesh = pc::read_mesh(argv[1]);
    pc::Scribbles scribbles = pc::read_scribbles(argv[2]);
    pc::validate_scribbles(scribbles, mesh, argv[2]);
    if (scribbles.strokes.size() < 2) throw pc::InputError(argv[2], "strokes", "the example needs two strokes");

    pc::Colorizer session(mesh);
    // Start without the last stroke.
    pc::Stroke last = scribbles.strokes.back();
    scribbles.strokes.pop_back();
    auto constraints = [&] { return pc::scribble_constraints(session.mesh(), session.topology(), session.locator(), scribbles); };
    const pc::Coloring before = session.solve(constraints());

    scribbles.strokes.push_back(last);  // add a stroke
    const pc::Coloring added = session.solve(constraints());
    const bool add_incremental = session.last_probabilities().incremental;

    scribbles.strokes.pop_back();  // remove it
    const pc::Coloring removed = session.solve(constraints());
    const bool remove_incremental = session.last_probabilities().incremental;

    std::printf("added stroke %s: %d vertices changed label (%s, %.3f s)\n", last.color.c_str(),
                differing_labels(before, added), add_incremental ? "update" : "factorization", added.solve_seconds);
    std::printf("removed it: %d vertices differ from the first result (%s, %.3f s)\n",
                differing_labels(before, removed), remove_incremental ? "update" : "factorization",
                removed.solve_seconds);
    return differing_labels(before, removed) == 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "session: %s\n", e.what());
    return 1;
  }
}
