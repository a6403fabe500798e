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
