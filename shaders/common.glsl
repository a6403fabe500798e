// Shared by the compute shaders: a flat invocation index over 2D dispatches, so element-wise
// kernels can cover more elements than maxComputeWorkGroupCount.x * local size allows.
#extension GL_EXT_control_flow_attributes : require

uint flat_index() {
  return gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * gl_WorkGroupSize.x;
}

// a / d for 0 <= a < 2^31 and a divisor d >= 1 the same for the whole dispatch, by a multiply
// and a shift (Granlund-Montgomery): md = (m, l) from kernels::fast_divisor(d), with
// l = ceil(log2 d) and m = ceil(2^(31 + l) / d). CPU devices have no vector integer divide
// (llvmpipe divides lane by lane, ~25 cycles each), which made index arithmetic the cost of
// the bandwidth-bound kernels.
uint fast_div(uint a, uvec2 md) {
  uint hi, lo;
  umulExtended(a, md.x, hi, lo);
  return md.y == 0u ? a : hi >> (md.y - 1u);
}

// WORKGROUP_SUM(VALUES, COUNT, PARTIAL): the sums over the workgroup of every invocation's
// VALUES[0 .. COUNT), left in VALUES of invocation 0. Added within each subgroup, then across
// subgroups by invocation 0 in subgroup order (the same result on every run), through PARTIAL,
// a shared array of at least gl_NumSubgroups x COUNT. One barrier: on llvmpipe a barrier
// switches through every SIMD thread of the workgroup, and the shared-memory tree of log2(L)
// barriers this replaced cost the loss passes more than their arithmetic. A macro, as VALUES
// and PARTIAL differ in type and length between shaders; the shader enables
// GL_KHR_shader_subgroup_arithmetic.
#define WORKGROUP_SUM(VALUES, COUNT, PARTIAL)                                                         \
  {                                                                                                   \
    [[unroll]] for (int j_ = 0; j_ < (COUNT); ++j_) VALUES[j_] = subgroupAdd(VALUES[j_]);            \
    if (subgroupElect())                                                                              \
      [[unroll]] for (int j_ = 0; j_ < (COUNT); ++j_) PARTIAL[gl_SubgroupID][j_] = VALUES[j_];       \
    barrier();                                                                                        \
    if (gl_LocalInvocationIndex == 0)                                                                 \
      [[unroll]] for (int j_ = 0; j_ < (COUNT); ++j_) {                                               \
        VALUES[j_] = PARTIAL[0][j_];                                                                  \
        for (uint s_ = 1; s_ < gl_NumSubgroups; ++s_) VALUES[j_] += PARTIAL[s_][j_];                  \
      }                                                                                               \
  }
