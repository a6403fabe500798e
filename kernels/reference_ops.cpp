// CPU references for the bandwidth-bound kernels: plain loops, sums in double.
#include <algorithm>
#include <cmath>
#include <limits>

#include "reference.hpp"

namespace nvs::ref {

float act(int a, float x, float param) {
  switch (a) {
    case 1: return std::max(x, 0.0f);
    case 2: return x > 0 ? x : x * param;
    case 3: return x > 0 ? x : param * std::expm1(x);
    case 4: return 1.0f / (1.0f + std::exp(-x));
    case 5: return std::clamp(x, 0.0f, 1.0f);
    default: return x;
  }
}

float act_grad(int a, float v, float param) {
  switch (a) {
    case 1: return v > 0 ? 1.0f : 0.0f;
    case 2: return v > 0 ? 1.0f : param;
    case 3: return v > 0 ? 1.0f : v + param;
    case 4: return v * (1.0f - v);
    case 5: return v >= 0 && v <= 1 ? 1.0f : 0.0f;
    default: return 1.0f;
  }
}

BnResult batchnorm_forward(std::span<const float> x, int64_t N, int64_t C, int64_t S, std::span<const float> gamma,
                           std::span<const float> beta, std::span<float> rm, std::span<float> rv, bool training, float eps,
                           float momentum) {
  BnResult r{std::vector<float>(x.size()), std::vector<float>(size_t(C)), std::vector<float>(size_t(C))};
  const double n = double(N * S);
  for (int64_t c = 0; c < C; ++c) {
    double mean = rm[size_t(c)], var = rv[size_t(c)];
    if (training) {
      double s = 0, q = 0;
      for (int64_t b = 0; b < N; ++b)
        for (int64_t i = 0; i < S; ++i) s += x[size_t((b * C + c) * S + i)];
      mean = s / n;
      for (int64_t b = 0; b < N; ++b)
        for (int64_t i = 0; i < S; ++i) q += std::pow(x[size_t((b * C + c) * S + i)] - mean, 2);
      var = q / n;
      rm[size_t(c)] = float((1 - momentum) * rm[size_t(c)] + momentum * mean);
      rv[size_t(c)] = float((1 - momentum) * rv[size_t(c)] + momentum * (n > 1 ? var * n / (n - 1) : var));
    }
    const double invstd = 1.0 / std::sqrt(var + eps);
    r.mean[size_t(c)] = float(mean), r.invstd[size_t(c)] = float(invstd);
    for (int64_t b = 0; b < N; ++b)
      for (int64_t i = 0; i < S; ++i) {
        const size_t k = size_t((b * C + c) * S + i);
        r.y[k] = float((x[k] - mean) * invstd * gamma[size_t(c)] + beta[size_t(c)]);
      }
  }
  return r;
}

void batchnorm_backward(std::span<const float> x, std::span<const float> gy, int64_t N, int64_t C, int64_t S,
                        std::span<const float> gamma, const BnResult& f, bool training, std::span<float> gx, std::span<float> dgamma,
                        std::span<float> dbeta) {
  const double n = double(N * S);
  for (int64_t c = 0; c < C; ++c) {
    double s0 = 0, s1 = 0;
    const double mean = f.mean[size_t(c)], invstd = f.invstd[size_t(c)];
    for (int64_t b = 0; b < N; ++b)
      for (int64_t i = 0; i < S; ++i) {
        const size_t k = size_t((b * C + c) * S + i);
        s0 += gy[k], s1 += gy[k] * (x[k] - mean);
      }
    dgamma[size_t(c)] = float(s1 * invstd), dbeta[size_t(c)] = float(s0);
    for (int64_t b = 0; b < N; ++b)
      for (int64_t i = 0; i < S; ++i) {
        const size_t k = size_t((b * C + c) * S + i);
        double g = gy[k];
        if (training) g -= (s0 + (x[k] - mean) * invstd * invstd * s1) / n;
        gx[k] = float(gamma[size_t(c)] * invstd * g);
      }
  }
}

void maxpool_forward(const PoolGeom& g, std::span<const float> x, std::span<float> y, std::vector<int64_t>& argmax) {
  const int64_t isz = g.in[0] * g.in[1] * g.in[2], osz = g.out[0] * g.out[1] * g.out[2];
  argmax.assign(size_t(g.planes * osz), -1);
  for (int64_t pl = 0; pl < g.planes; ++pl)
    for (int64_t o = 0; o < osz; ++o) {
      const int64_t oz = o / (g.out[1] * g.out[2]), oy = o / g.out[2] % g.out[1], ox = o % g.out[2];
      float best = -std::numeric_limits<float>::infinity();
      int64_t at = -1;
      for (int64_t kz = 0; kz < g.k[0]; ++kz)
        for (int64_t ky = 0; ky < g.k[1]; ++ky)
          for (int64_t kx = 0; kx < g.k[2]; ++kx) {
            const int64_t z = oz * g.s[0] - g.p[0] + kz, yy = oy * g.s[1] - g.p[1] + ky, xx = ox * g.s[2] - g.p[2] + kx;
            if (z < 0 || yy < 0 || xx < 0 || z >= g.in[0] || yy >= g.in[1] || xx >= g.in[2]) continue;
            const int64_t i = (z * g.in[1] + yy) * g.in[2] + xx;
            const float v = x[size_t(pl * isz + i)];
            if (at < 0 || v > best) best = v, at = i;
          }
      y[size_t(pl * osz + o)] = best;
      argmax[size_t(pl * osz + o)] = at;
    }
}

void maxpool_backward(const PoolGeom& g, std::span<const float> gy, const std::vector<int64_t>& argmax, std::span<float> gx) {
  const int64_t isz = g.in[0] * g.in[1] * g.in[2], osz = g.out[0] * g.out[1] * g.out[2];
  std::fill(gx.begin(), gx.end(), 0.0f);
  for (int64_t pl = 0; pl < g.planes; ++pl)
    for (int64_t o = 0; o < osz; ++o) gx[size_t(pl * isz + argmax[size_t(pl * osz + o)])] += gy[size_t(pl * osz + o)];
}

void softmax(std::span<const float> x, int64_t outer, int64_t axis, int64_t inner, std::span<float> y) {
  for (int64_t o = 0; o < outer; ++o)
    for (int64_t i = 0; i < inner; ++i) {
      auto at = [&](int64_t j) { return size_t((o * axis + j) * inner + i); };
      double m = -std::numeric_limits<double>::infinity(), s = 0;
      for (int64_t j = 0; j < axis; ++j) m = std::max(m, double(x[at(j)]));
      for (int64_t j = 0; j < axis; ++j) s += std::exp(x[at(j)] - m);
      for (int64_t j = 0; j < axis; ++j) y[at(j)] = float(std::exp(x[at(j)] - m) / s);
    }
}

void softmax_backward(std::span<const float> y, std::span<const float> gy, int64_t outer, int64_t axis, int64_t inner,
                      std::span<float> gx) {
  for (int64_t o = 0; o < outer; ++o)
    for (int64_t i = 0; i < inner; ++i) {
      auto at = [&](int64_t j) { return size_t((o * axis + j) * inner + i); };
      double dot = 0;
      for (int64_t j = 0; j < axis; ++j) dot += double(y[at(j)]) * gy[at(j)];
      for (int64_t j = 0; j < axis; ++j) gx[at(j)] = float(y[at(j)] * (gy[at(j)] - dot));
    }
}

// BCE of one element and dL/dr (0 where r was clamped), both for a mean over `count`.
static double bce_term(double r, double t, double eps, double count, double& dr) {
  const double rc = std::clamp(r, eps, 1 - eps);
  dr = (r >= eps && r <= 1 - eps) ? (rc - t) / (rc * (1 - rc)) / count : 0.0;
  return -(t * std::max(std::log(rc), -100.0) + (1 - t) * std::max(std::log(1 - rc), -100.0)) / count;
}

double weighted_bce(std::span<const float> V, std::span<const float> p, std::span<const float> t, int64_t B, int64_t K, int64_t N,
                    float eps, std::span<float> dV, std::span<float> dp) {
  double loss = 0;
  std::vector<double> dps(size_t(B * K), 0.0);
  for (int64_t b = 0; b < B; ++b)
    for (int64_t n = 0; n < N; ++n) {
      double r = 0, dr;
      for (int64_t k = 0; k < K; ++k) r += double(p[size_t(b * K + k)]) * V[size_t((b * K + k) * N + n)];
      loss += bce_term(r, t[size_t(b * N + n)], eps, double(B * N), dr);
      for (int64_t k = 0; k < K; ++k) {
        if (!dV.empty()) dV[size_t((b * K + k) * N + n)] = float(p[size_t(b * K + k)] * dr);
        dps[size_t(b * K + k)] += V[size_t((b * K + k) * N + n)] * dr;
      }
    }
  if (!dp.empty())
    for (size_t i = 0; i < dps.size(); ++i) dp[i] = float(dps[i]);
  return loss;
}

double bce(std::span<const float> r, std::span<const float> t, float eps, std::span<float> dr) {
  double loss = 0, d;
  for (size_t i = 0; i < r.size(); ++i) {
    loss += bce_term(r[i], t[i], eps, double(r.size()), d);
    if (!dr.empty()) dr[i] = float(d);
  }
  return loss;
}

std::vector<float> iou_counts(std::span<const float> pred, std::span<const float> target, int64_t B,
                              const std::vector<float>& th) {
  const int64_t N = int64_t(pred.size()) / B, T = int64_t(th.size());
  std::vector<float> c(size_t(B * 2 * T), 0.0f);
  for (int64_t b = 0; b < B; ++b)
    for (int64_t n = 0; n < N; ++n) {
      const bool occ = target[size_t(b * N + n)] > 0.5f;
      for (int64_t j = 0; j < T; ++j) {
        const bool on = pred[size_t(b * N + n)] >= th[size_t(j)];
        c[size_t(b * 2 * T + j)] += float(on && occ);
        c[size_t((b * 2 + 1) * T + j)] += float(on || occ);
      }
    }
  return c;
}

void adam_step(std::span<float> w, std::span<const float> g, std::span<float> m, std::span<float> v, int64_t step, float lr, float b1,
               float b2, float eps, float wd, float clip) {
  const double bc1 = 1 - std::pow(double(b1), double(step)), bc2 = 1 - std::pow(double(b2), double(step));
  for (size_t i = 0; i < w.size(); ++i) {
    const double gi = double(g[i]) * clip + wd * w[i];
    m[i] = float(b1 * m[i] + (1 - b1) * gi);
    v[i] = float(b2 * v[i] + (1 - b2) * gi * gi);
    w[i] = float(w[i] - lr / bc1 * m[i] / (std::sqrt(double(v[i])) / std::sqrt(bc2) + eps));
  }
}

void sgd_step(std::span<float> w, std::span<const float> g, std::span<float> m, int64_t step, float lr, float momentum, float wd,
              float clip) {
  for (size_t i = 0; i < w.size(); ++i) {
    const double gi = double(g[i]) * clip + wd * w[i];
    m[i] = float(step == 1 ? gi : momentum * m[i] + gi);
    w[i] = float(w[i] - lr * m[i]);
  }
}

}  // namespace nvs::ref
