#version 450
#extension GL_GOOGLE_include_directive : require
// Plain GEMM (the core and its notes are in gemm_tiled.glsl).
#include "gemm_tiled.glsl"
