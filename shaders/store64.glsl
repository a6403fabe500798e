// STORE_VEC4(words, vecs, i, x): element i of a storage buffer seen as vec4s (`vecs`) set to
// x; in the STORE64 build of a shader (cmake/Shaders.cmake) as two 64-bit words through
// `words`, a u64vec2 view of the same binding that WORDS_VIEW(binding, block, words) declares
// there. llvmpipe stores lane by lane and a component at a time, each with its own bounds
// check: two components a vec4 halve those stores (the paper decoder's weight pass, its
// products along x skipped: 102-113 -> 86-87 ms; the fused loss's backward: a median 1.78 ->
// 1.42 ms; bench/RESULTS.md, 2026-12-21). Needs shaderInt64, which kernels/dispatch.cpp checks
// before it takes a STORE64 build. Included before the shader's declarations (it may enable an
// extension).
#ifdef STORE64
#extension GL_ARB_gpu_shader_int64 : require
u64vec2 vec4_words(vec4 x) { return u64vec2(packUint2x32(floatBitsToUint(x.xy)), packUint2x32(floatBitsToUint(x.zw))); }
#define STORE_VEC4(words, vecs, i, x) words[i] = vec4_words(x)
#define WORDS_VIEW(binding_, block, words) layout(binding = binding_) writeonly buffer block { u64vec2 words[]; };
// STORE_VEC4_PAIR(wide, vecs, i, x, y): elements i (even) and i + 1 set to x and y; in the
// STORE64 build as one u64vec4 through `wide`, which WIDE_WORDS_VIEW declares. llvmpipe runs one
// loop over the lanes a store, its components inside: one store of four words instead of two of
// two (the fused loss's backward, with two vec4s a lane: a median 2.22 -> 1.68 ms, bench/RESULTS.md,
// 2026-12-21).
#define STORE_VEC4_PAIR(wide, vecs, i, x, y) wide[(i) / 2] = u64vec4(vec4_words(x), vec4_words(y))
#define WIDE_WORDS_VIEW(binding_, block, wide) layout(binding = binding_) writeonly buffer block { u64vec4 wide[]; };
#else
#define STORE_VEC4(words, vecs, i, x) vecs[i] = (x)
#define WORDS_VIEW(binding_, block, words)
#define STORE_VEC4_PAIR(wide, vecs, i, x, y) vecs[i] = (x), vecs[(i) + 1] = (y)
#define WIDE_WORDS_VIEW(binding_, block, wide)
#endif
