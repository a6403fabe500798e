#version 450
#extension GL_GOOGLE_include_directive : require
// Batch-norm per-channel coefficients, one invocation per channel (PyTorch's semantics):
//   MODE 0 (training): from the batch mean and biased variance, invstd = 1 / sqrt(var + eps);
//          running_mean += momentum (mean - running_mean), running_var likewise with the
//          unbiased variance var * n / (n - 1).
//   MODE 1 (eval): mean and invstd from the running statistics.
// Both: scale = gamma invstd, shift = beta - mean scale, so that y = x scale + shift.
//   MODE 2 (backward): dgamma (+)= s1 invstd, dbeta (+)= s0 (beta = accumulate).
layout(local_size_x = 64) in;
layout(constant_id = 0) const int MODE = 0;
layout(std430, binding = 0) buffer Stats { float st[]; };  // mean, var, invstd, scale, shift, s0, s1 (C each)
layout(std430, binding = 1) readonly buffer Gamma { float gamma[]; };
layout(std430, binding = 2) readonly buffer Beta { float beta[]; };
layout(std430, binding = 3) buffer RunMean { float rmean[]; };
layout(std430, binding = 4) buffer RunVar { float rvar[]; };
layout(std430, binding = 5) buffer DGamma { float dgamma[]; };
layout(std430, binding = 6) buffer DBeta { float dbeta[]; };
layout(push_constant) uniform Push {
  int channels;
  float n, eps, momentum, accumulate;
  int st_off, gamma_off, beta_off, rmean_off, rvar_off, dgamma_off, dbeta_off;
} p;
void main() {
  const int c = int(gl_GlobalInvocationID.x), C = p.channels;
  if (c >= C) return;
  const int s = p.st_off + c;
  if (MODE == 2) {
    const float s0 = st[s + 5 * C], s1 = st[s + 6 * C], invstd = st[s + 2 * C];
    dgamma[p.dgamma_off + c] = s1 * invstd + p.accumulate * dgamma[p.dgamma_off + c];
    dbeta[p.dbeta_off + c] = s0 + p.accumulate * dbeta[p.dbeta_off + c];
    return;
  }
  float mean, invstd;
  if (MODE == 0) {
    mean = st[s];
    const float var = st[s + C];
    invstd = inversesqrt(var + p.eps);
    const float unbiased = p.n > 1.0 ? var * p.n / (p.n - 1.0) : var;
    rmean[p.rmean_off + c] = mix(rmean[p.rmean_off + c], mean, p.momentum);
    rvar[p.rvar_off + c] = mix(rvar[p.rvar_off + c], unbiased, p.momentum);
  } else {
    mean = rmean[p.rmean_off + c];
    invstd = inversesqrt(rvar[p.rvar_off + c] + p.eps);
    st[s] = mean;
  }
  const float scale = gamma[p.gamma_off + c] * invstd;
  st[s + 2 * C] = invstd;
  st[s + 3 * C] = scale;
  st[s + 4 * C] = beta[p.beta_off + c] - mean * scale;
}
