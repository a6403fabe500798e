// Shared by the compute shaders: a flat invocation index over 2D dispatches, so element-wise
// kernels can cover more elements than maxComputeWorkGroupCount.x * local size allows.
#extension GL_EXT_control_flow_attributes : require

uint flat_index() {
  return gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * gl_WorkGroupSize.x;
}
