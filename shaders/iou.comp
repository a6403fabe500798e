#version 450
#extension GL_GOOGLE_include_directive : require
// IoU counts for evaluation, one workgroup per sample and up to 8 thresholds at once: a voxel
// is predicted at threshold th when pred >= th (as Pix2Vox), occupied when target > 0.5.
// inter[b][j] and uni[b][j] are counts (exact in float up to 2^24 voxels).
layout(local_size_x_id = 0) in;
layout(binding = 0) readonly buffer Pred { float pred[]; };
layout(binding = 1) readonly buffer Target { float target[]; };
layout(binding = 2) writeonly buffer Counts { float counts[]; };  // B x 2 x T: intersections, unions
layout(push_constant) uniform Push { int N, T; int pred_off, target_off, counts_off; float th[8]; } p;
const int L = int(gl_WorkGroupSize.x);
shared uint partial[L][16];

void main() {
  const int b = int(gl_WorkGroupID.x), lane = int(gl_LocalInvocationID.x);
  uint inter[8], uni[8];
  for (int j = 0; j < 8; ++j) inter[j] = 0u, uni[j] = 0u;
  for (int n = lane; n < p.N; n += L) {
    const float pv = pred[p.pred_off + b * p.N + n];
    const bool occ = target[p.target_off + b * p.N + n] > 0.5;
    for (int j = 0; j < p.T; ++j) {
      const bool on = pv >= p.th[j];
      inter[j] += uint(on && occ);
      uni[j] += uint(on || occ);
    }
  }
  for (int j = 0; j < 8; ++j) partial[lane][j] = inter[j], partial[lane][8 + j] = uni[j];
  barrier();
  for (int w = L / 2; w > 0; w /= 2) {
    if (lane < w)
      for (int j = 0; j < 16; ++j) partial[lane][j] += partial[lane + w][j];
    barrier();
  }
  if (lane == 0)
    for (int j = 0; j < p.T; ++j) {
      counts[p.counts_off + (b * 2) * p.T + j] = float(partial[0][j]);
      counts[p.counts_off + (b * 2 + 1) * p.T + j] = float(partial[0][8 + j]);
    }
}
