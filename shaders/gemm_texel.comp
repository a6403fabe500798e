#version 450
#extension GL_GOOGLE_include_directive : require
// Plain GEMM (the core and its notes are in gemm_texel.glsl).
#include "gemm_texel.glsl"
