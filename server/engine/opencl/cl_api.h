// The one place the OpenCL C API is included: the engine targets OpenCL 1.2 (what PoCL and every
// other driver we meet offers), so the headers must not expose 2.x/3.x-only declarations.
#pragma once

#ifndef CL_TARGET_OPENCL_VERSION
#define CL_TARGET_OPENCL_VERSION 120
#endif
#include <CL/cl.h>
