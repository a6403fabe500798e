#version 450
#extension GL_GOOGLE_include_directive : require
// Batch-norm per-channel coefficients, one invocation per channel, after channel_reduce.comp's
// sums over a whole tensor (kernels/batchnorm.cpp's split plan; batchnorm.glsl has the maths):
//   MODE 0 (training): from the batch mean and biased variance in st's first two rows.
//   MODE 1 (eval): mean and invstd from the running statistics.
//   MODE 2 (backward): dgamma (+)= s1 invstd, dbeta (+)= s0 from st's last two rows.
#include "common.glsl"
#include "activation.glsl"
#define BN_BINDING 0
#include "batchnorm.glsl"
layout(local_size_x = 64) in;
layout(constant_id = 0) const int MODE = 0;
layout(push_constant) uniform Push {
  BnBindings b;
  float n, eps, momentum, accumulate;
} p;
void main() {
  const int c = int(gl_GlobalInvocationID.x), C = p.b.channels, s = p.b.st + c;
  if (c >= C) return;
  if (MODE == 0) {
    bn_training_coefficients(p.b, c, st[s], st[s + C], p.n, p.eps, p.momentum);
  } else if (MODE == 1) {
    const float mean = rmean[p.b.rmean + c], invstd = inversesqrt(rvar[p.b.rvar + c] + p.eps);
    const float scale = gamma[p.b.gamma + c] * invstd;
    st[s] = mean;
    st[s + 2 * C] = invstd;
    st[s + 3 * C] = scale;
    st[s + 4 * C] = beta[p.b.beta + c] - mean * scale;
  } else {
    bn_parameter_gradients(p.b, c, st[s + 5 * C], st[s + 6 * C], p.accumulate);
  }
}
