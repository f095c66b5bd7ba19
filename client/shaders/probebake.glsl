// probebake runtime shading library, GLSL form. Use:
//   #version 450
//   #extension GL_GOOGLE_include_directive : require
//   #include "probebake.glsl"
// The functions (documented in probebake_core.h, kept in kernels/ beside the OpenCL code that
// uses it too: copy it next to this file, or add kernels/ to the include path) take already-fetched texel values; sample the
// bake's cube levels with textureLod(cube, dir, pb_lod_...(...)), the irradiance map with
// texture(irradiance, n), the DFG LUT with texture(dfg, pb_dfg_coord(n_dot_v, roughness)).
#ifndef PROBEBAKE_GLSL
#define PROBEBAKE_GLSL
#define PB_GLSL 1
#include "probebake_core.h"
#endif
