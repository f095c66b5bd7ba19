// probebake runtime shading library, HLSL form (SM 5+). Use: #include "probebake.hlsl".
// The functions (documented in probebake_core.h, kept in kernels/ beside the OpenCL code that
// uses it too: copy it next to this file, or add kernels/ to the include path) take already-fetched texel values; sample the
// bake's cube levels with cube.SampleLevel(s, dir, pb_lod_...(...)), the irradiance map with
// irradiance.SampleLevel(s, n, 0), the DFG LUT at pb_dfg_coord(n_dot_v, roughness).
#ifndef PROBEBAKE_HLSL
#define PROBEBAKE_HLSL
#define PB_HLSL 1
#include "probebake_core.h"
#endif
