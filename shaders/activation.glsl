// Activations shared by the element-wise kernels (ACT spec constant):
//   0 identity, 1 ReLU, 2 LeakyReLU (slope), 3 ELU (alpha), 4 sigmoid, 5 clamp to [0, 1].
// Derivatives are taken from the output y (PyTorch does the same for ELU and sigmoid), except
// clamp, whose gradient passes where 0 <= x <= 1 and so needs x.
float act(int a, float x, float param) {
  if (a == 1) return max(x, 0.0);
  if (a == 2) return x > 0.0 ? x : x * param;
  if (a == 3) return x > 0.0 ? x : param * (exp(x) - 1.0);
  if (a == 4) return 1.0 / (1.0 + exp(-x));
  if (a == 5) return clamp(x, 0.0, 1.0);
  return x;
}
// dy/dx from y (from x for clamp).
float act_grad(int a, float v, float param) {
  if (a == 1) return v > 0.0 ? 1.0 : 0.0;
  if (a == 2) return v > 0.0 ? 1.0 : param;
  if (a == 3) return v > 0.0 ? 1.0 : v + param;
  if (a == 4) return v * (1.0 - v);
  if (a == 5) return v >= 0.0 && v <= 1.0 ? 1.0 : 0.0;
  return 1.0;
}
