// Batch norm's per-channel coefficients and its per-texel arithmetic (PyTorch's semantics),
// shared by batchnorm_stats.comp and batchnorm_apply.comp (kernels/batchnorm.hpp's two plans).
// The coefficients live in `st`, seven rows of C floats: mean, var, invstd, scale, shift, s0, s1,
// with y = x scale + shift. The including shader includes activation.glsl first and, for the
// coefficients' functions, defines BN_BINDING, the first of the seven bindings they use.
#ifdef BN_BINDING
layout(std430, binding = BN_BINDING + 0) buffer Stats { float st[]; };
layout(std430, binding = BN_BINDING + 1) readonly buffer Gamma { float gamma[]; };
layout(std430, binding = BN_BINDING + 2) readonly buffer Beta { float beta[]; };
layout(std430, binding = BN_BINDING + 3) buffer RunMean { float rmean[]; };
layout(std430, binding = BN_BINDING + 4) buffer RunVar { float rvar[]; };
layout(std430, binding = BN_BINDING + 5) buffer DGamma { float dgamma[]; };
layout(std430, binding = BN_BINDING + 6) buffer DBeta { float dbeta[]; };
// Each binding's element offset, and st's row length C (kernels/batchnorm.hpp's
// BatchNorm::Bindings).
struct BnBindings {
  int channels, st, gamma, beta, rmean, rvar, dgamma, dbeta;
};

// Training mode, from channel c's batch mean and biased variance over n values: invstd = 1 /
// sqrt(var + eps), running_mean += momentum (mean - running_mean), running_var likewise with
// the unbiased variance var n / (n - 1). Stores every coefficient; returns (scale, shift).
vec2 bn_training_coefficients(BnBindings b, int c, float mean, float var, float n, float eps, float momentum) {
  const int s = b.st + c, C = b.channels;
  const float invstd = inversesqrt(var + eps), unbiased = n > 1.0 ? var * n / (n - 1.0) : var;
  rmean[b.rmean + c] = mix(rmean[b.rmean + c], mean, momentum);
  rvar[b.rvar + c] = mix(rvar[b.rvar + c], unbiased, momentum);
  const float scale = gamma[b.gamma + c] * invstd, shift = beta[b.beta + c] - mean * scale;
  st[s] = mean;
  st[s + C] = var;
  st[s + 2 * C] = invstd;
  st[s + 3 * C] = scale;
  st[s + 4 * C] = shift;
  return vec2(scale, shift);
}

// Backward, from s0 = sum g and s1 = sum g (x - mean) over channel c (g the gradient at the
// batch norm's output): dgamma (+)= s1 invstd, dbeta (+)= s0, added to when accumulate is 1.
void bn_parameter_gradients(BnBindings b, int c, float s0, float s1, float accumulate) {
  dgamma[b.dgamma + c] = s1 * st[b.st + c + 2 * b.channels] + accumulate * dgamma[b.dgamma + c];
  dbeta[b.dbeta + c] = s0 + accumulate * dbeta[b.dbeta + c];
}
#endif

// Forward: act(x scale + shift).
vec4 bn_forward(vec4 x, float scale, float shift, int act_code, float param) {
  const vec4 lin = fma(x, vec4(scale), vec4(shift));
  vec4 r;
  [[unroll]] for (int j = 0; j < 4; ++j) r[j] = act(act_code, lin[j], param);
  return r;
}

// Backward: gx = scale (g - train (s0 + (x - mean) invstd^2 s1) / n), where g = gy act'(y) is
// the gradient at the batch norm's output, y the activation's saved output (unread without one).
// k = (scale, mean, invstd) and sums = (s0, s1, n).
vec4 bn_backward(vec4 x, vec4 gy, vec4 y, vec3 k, vec3 sums, bool train, int act_code, float param) {
  vec4 g = gy;
  if (act_code != 0) [[unroll]] for (int j = 0; j < 4; ++j) g[j] *= act_grad(act_code, y[j], param);
  if (train) g -= (sums.x + (x - k.y) * k.z * k.z * sums.y) / sums.z;
  return k.x * g;
}
