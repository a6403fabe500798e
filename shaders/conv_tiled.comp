#version 450
#extension GL_GOOGLE_include_directive : require
// Implicit GEMM for convolutions: the GEMM core of gemm_tiled.glsl with the maps of
// gemm_maps.glsl (row-start table for op(B), grid store, bias, split K).
#define IMPLICIT
#include "gemm_tiled.glsl"
