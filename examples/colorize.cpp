// colorize MESH SCRIBBLES.json OUT.ply — read a mesh and a scribble file, colorize (the full
// method of Sections 3 and 4), write the colored mesh. The same result as
//   polychrome colorize MESH --scribbles SCRIBBLES.json -o OUT.ply
#include <cstdio>
#include <exception>

#include "polychrome/io/read_mesh.h"
#include "polychrome/io/write_mesh.h"
#include "polychrome/propagation/colorizer.h"
#include "polychrome/scribbles/scribbles_format.h"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: colorize MESH SCRIBBLES.json OUT.ply\n");
    return 2;
  }
  try {
    const polychrome::Mesh mesh = polychrome::read_mesh(argv[1]);
    const polychrome::Scribbles scribbles = polychrome::read_scribbles(argv[2]);
    polychrome::validate_scribbles(scribbles, mesh, argv[2]);

    polychrome::Colorizer colorizer(mesh);  // preprocessing: descriptors, valleys, field, weights
    const polychrome::Coloring result = colorizer.colorize(scribbles);

    polychrome::write_mesh(argv[3], mesh, &result.vertex_colors);
    std::printf("%d vertices, %d faces, %d uncolored\n", mesh.num_vertices(), mesh.num_faces(),
                result.uncolored_vertices);
  } catch (const std::exception& e) {  // InputError: "<file>: <place>: <problem>"
    std::fprintf(stderr, "colorize: %s\n", e.what());
    return 1;
  }
  return 0;
}
