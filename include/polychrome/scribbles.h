// polychrome — scribbles, all four parts in one include:
//   scribbles/scribbles_format.h      the scribble file (version 1)
//   scribbles/surface_locator.h       closest surface point of a position
//   scribbles/stroke_triangles.h      the triangles a stroke crosses
//   scribbles/scribble_constraints.h  strokes → vertex constraints (Sec. 3), feature lines
#pragma once

#include "polychrome/scribbles/scribble_constraints.h"
#include "polychrome/scribbles/scribbles_format.h"
#include "polychrome/scribbles/stroke_triangles.h"
#include "polychrome/scribbles/surface_locator.h"
