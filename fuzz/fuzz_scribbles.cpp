// libFuzzer target: parse_scribbles (the scribble JSON format). InputError is the expected
// refusal; a parsed result must serialize and parse back to the same strokes.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "polychrome/error.h"
#include "polychrome/scribbles/scribbles_format.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  polychrome::Scribbles s;
  try {
    s = polychrome::parse_scribbles(text, "fuzz.json");
  } catch (const polychrome::InputError&) {
    return 0;
  }
  polychrome::Scribbles again;
  try {
    again = polychrome::parse_scribbles(polychrome::scribbles_to_json(s), "round-trip.json");
  } catch (const polychrome::InputError& e) {
    std::fprintf(stderr, "serialized scribbles do not parse back: %s\n", e.what());
    std::abort();
  }
  if (again.strokes.size() != s.strokes.size() || again.feature_lines.size() != s.feature_lines.size()) {
    std::fprintf(stderr, "scribble round trip changed the stroke count\n");
    std::abort();
  }
  for (size_t i = 0; i < s.strokes.size(); ++i)
    if (again.strokes[i].color != s.strokes[i].color || again.strokes[i].points.size() != s.strokes[i].points.size()) {
      std::fprintf(stderr, "scribble round trip changed stroke %zu\n", i);
      std::abort();
    }
  return 0;
}
