#include "conv.hpp"

#include <algorithm>
#include <bit>
#include <numeric>

#include "dispatch.hpp"
#include "elementwise.hpp"
#include "reduce.hpp"

namespace nvs::kernels {

ConvSpec ConvSpec::conv2d(int k, int s, int p, int d) { return {2, {1, k, k}, {1, s, s}, {0, p, p}, {1, d, d}, {0, 0, 0}, false}; }
ConvSpec ConvSpec::conv3d(int k, int s, int p, int d) { return {3, {k, k, k}, {s, s, s}, {p, p, p}, {d, d, d}, {0, 0, 0}, false}; }
ConvSpec ConvSpec::conv_transpose3d(int k, int s, int p, int op) {
  return {3, {k, k, k}, {s, s, s}, {p, p, p}, {1, 1, 1}, {op, op, op}, true};
}

std::string ConvSpec::describe() const {
  auto axes = [&](const std::array<int, 3>& a) {  // one number when every axis has it
    if (a[2] == a[1] && (dims == 2 || a[1] == a[0])) return std::to_string(a[2]);
    std::string s;
    for (int i = 3 - dims; i < 3; ++i) {
      if (!s.empty()) s += ',';
      s += std::to_string(a[i]);
    }
    return s;
  };
  std::string s = transposed ? "conv_transpose" : "conv";
  s += std::to_string(dims) + "d k" + axes(kernel) + " s" + axes(stride) + " p" + axes(padding) + " d" + axes(dilation);
  if (transposed) s += " op" + axes(output_padding);
  return s;
}

namespace {

// The texel variant's block: WY x WX invocations of TM rows x 4 TG columns each (lanes along
// K with lanes_k: gemm_texel.glsl's LANES_K). 32 x 32 (32 x 16 where that pads fewer columns)
// is the fastest block on products with many rows (bench/RESULTS.md); a product with few (a
// convolution to 1-16 channels: the decoder's last layers, the fusion's score net, the
// refiner's narrow layers) takes the smallest TM of 4, 8, 16 that covers M and wider rows of
// columns instead, so the block is not mostly padding. (Few sizes, not one per M: each is
// another llvmpipe compile, 5-45 s.)
struct TexelBlock {
  uint32_t wx, wy, tm, tg;
  bool lanes_k = false;
  uint32_t rows() const { return wy * tm; }
  uint32_t columns() const { return (lanes_k ? 1 : wx) * 4 * tg; }
};
TexelBlock texel_block(int64_t M, int64_t N, int64_t K, bool trans_a, uint32_t subgroup) {
  // A few columns and a long K (a linear layer's batch, a convolution at batch 1 on 2^3): one
  // invocation holds every column and the 8 lanes of a workgroup, one subgroup on lavapipe
  // (devices with other subgroup sizes keep the blocks below), split K, so that they read
  // consecutive texels of A's rows. Lanes along N (below) computed 32 columns for N = 8 and read
  // A rows K apart: 0.3-11 GFLOP/s (bench/RESULTS.md) where the core reaches 30. With A stored
  // K x M from K = 256 on: the scatter of the paper's strided 3x3 at 8^2 (K = 256, N = 16) took
  // 3.04-3.11 ms with two lanes along N, one computing past N, against 1.13-1.15.
  if (subgroup == 8 && M > 16 && N <= 32 && (K >= 1024 || (trans_a && K >= 256))) {
    const uint32_t tg = uint32_t(N + 3) / 4;
    // Rows per invocation, measured (bench/RESULTS.md): with A stored K x M each lane reads TM
    // consecutive elements of a row, so more rows read longer runs: 128 for up to 8 columns (the
    // paper decoder's first layer, a scatter that skips its products outside the input: 35-37
    // ms against 42-48 with 64, whose 1,024 accumulators held 58% zeros; 256 was no faster and
    // its first run took 200 s, compiling, against 50), 32 for more (the linear layer's 24: 28
    // ms against 37 with 64 and 36 with 16); with A stored M x K, 16 for more than 8 columns
    // (19.5-19.9 ms against 20.8-25.0 with 32), else 32.
    const uint32_t tm = trans_a ? (tg <= 2 ? 128 : 32) : (tg <= 2 ? 32 : 16);
    return {8, 1, tm, tg, true};
  }
  // Few rows and few columns over a long K, as in the weight passes of layers with few output
  // channels and few input taps (the fusion's and the refiner's at 32^3, the decoder's last
  // 1x1, the trunk's first layer): K split the same way, an invocation every column of its rows
  // when that is at most 512 accumulators. With lanes along N their 64-column blocks computed 1
  // of 64 columns for the decoder's 8 -> 1 (76.5 -> 11.5-15.0 ms); 22x3x64^2 -> 16 took 24.2
  // against 5.1, the fusion's 2 -> 1 40 against 14-18 (bench/RESULTS.md). With 972 or more
  // accumulators (the fusion's 9 -> 4) it was no faster.
  // Rows an invocation for M <= 16: one or two rows as they are where A is read by rows (the
  // fusion's last layers and the decoder's 1x1 to one channel computed 4 rows for 1 or 2:
  // their forwards 10-18% and weight passes 7-30% slower, bench/RESULTS.md), else 4, 8 or 16
  // (A stored K x M is read a texel of four rows at a time).
  const int64_t tm_small = M <= 2 && !trans_a ? M : M <= 4 ? 4 : M <= 8 ? 8 : 16;
  if (subgroup == 8 && K >= 1024 && M <= 16 && tm_small * ((N + 3) / 4 * 4) <= 512)
    return {8, 1, uint32_t(tm_small), uint32_t(N + 3) / 4, true};
  // 32 columns a workgroup when N is at most 32; 96 (TG 3) when 128 would compute at least 8/7
  // as many: the transposed convolutions from 2^3 have N = 192 (24 samples x 8 points), of which
  // 128-column rows computed 256. 32 x 32 blocks, one row of invocations a workgroup (256
  // columns), unless they compute more than 8/7 of the columns the narrower ones do: forwards
  // and data passes ran 7-18% faster with them, weight passes -5% to +4% (the small transposed
  // convolution from 4^3's forward 37.5-38.0 -> 44.0-45.4 GFLOP/s; bench/RESULTS.md).
  if (M > 16) {
    const auto padded = [&](int64_t cols) { return (N + cols - 1) / cols * cols; };
    if (N <= 32) return {2, 4, 32, 4};
    // 64 columns (TG 2) for at most 64: batch 1 on 4^3 and 8^2 grids (the paper decoder's
    // scatters from 4^3, its encoder's 1x1 at 8^2), whose 96-column blocks computed a third
    // past N: 19 -> 13 ms for the transposed convolution 512 -> 128, 0.53 -> 0.39 for the 1x1
    // (bench/RESULTS.md). (Two lanes of 32 columns were slower still: rows of A lane by lane.)
    // Two rows of invocations, 64 rows, for at most 128 rows, so that there are two workgroups
    // for two cores: the paper's transposed convolution 128 -> 64 from 4^3, whose backward-data
    // is a product of 128 x 64 over K = 4,096, 3.60-3.76 -> 2.24-2.32 ms.
    if (N <= 64) return M <= 128 ? TexelBlock{8, 2, 32, 2} : TexelBlock{8, 4, 32, 2};
    const uint32_t tg = 8 * padded(96) <= 7 * padded(128) ? 3u : 4u;
    if (7 * padded(256) <= 8 * padded(32 * tg)) return {8, 1, 32, 8};
    return {8, 4, 32, tg};
  }
  return {N <= 64 ? 2u : 8u, 1, uint32_t(tm_small), 8};
}
// The tiled variant's block (GPUs): 16 x 16 invocations over 64 x 64 outputs, K steps of 16.
constexpr uint32_t kTiledLocal = 16, kTiledBlock = 64, kTiledK = 16;

using Axes = std::array<int64_t, 3>;  // z, y, x
int64_t prod(const Axes& a) { return a[0] * a[1] * a[2]; }
int64_t round4(int64_t v) { return (v + 3) / 4 * 4; }

// Every pass is a pass of the "equivalent" (non-transposed) convolution: a transposed
// convolution's forward is the backward-data of the convolution whose input is its output.
struct Geometry {
  int64_t batch, cin, cout;
  Axes in, out, k, s, p, d;
  Axes tap_axes(int64_t t) const { return Axes{t / (k[1] * k[2]), t / k[2] % k[1], t % k[2]}; }  // tap t's (z, y, x)
};

struct RegridPush {  // shaders/regrid.comp
  int32_t len, cs, channels, batch;
  int32_t s[3], g[3], pad[3], extent[3];
  int32_t src_off, dst_off;
  int32_t samples, src_texel_off;
  int32_t row_points, quads;
  FastDivisor div_cs, div_gx, div_gy, div_gz, div_batch;
};
struct ConvPush {  // shaders/gemm_push.glsl with IMPLICIT
  int32_t M, N, K, lda, ldb, ldc;
  float alpha, beta;
  int32_t a_off, b_off, c_off;
  int32_t k_chunk, bias_off;
  int32_t g3, g2, g1;
  int32_t mul[3], add[3], lim[3];
  int32_t om, ob, oz, oy, ox;
  int32_t batch;
  int32_t phase_table;
};

// One layout of an NCDHW tensor for the GEMM: zero-padded by `pad` in front, split into
// `s` phases per axis, on a grid `g`; channel-major with the batch inside. For the texel
// variant, either interleaved (four samples side by side at each grid point: every tap starts
// on a whole texel) or in four shifted copies (a tap starts anywhere); see interleaves().
// Channels-last instead (plan_point_columns()): each grid point's cs channels side by side
// (zero past `channels`), samples outer, no phases.
struct Layout {
  Axes s{1, 1, 1}, g{1, 1, 1}, pad{0, 0, 0}, extent{1, 1, 1};
  int64_t channels = 0, batch = 0, cs = 0, len = 0;
  bool shift4 = false, interleave = false, channels_last = false;
  int64_t g3() const { return prod(g); }
  int64_t slots() const { return interleave ? round4(batch) : batch; }  // samples, padding included
  int64_t floats() const { return shift4 ? 4 * len : len; }
  // Element offset of phase `ph` and grid offset t (per axis) in channel c.
  int64_t offset(int64_t c, const Axes& ph, const Axes& t) const {
    if (channels_last) return ((t[0] * g[1] + t[1]) * g[2] + t[2]) * cs + c;  // sample 0
    const int64_t phase = (ph[0] * s[1] + ph[1]) * s[2] + ph[2];
    return c * cs + phase * slots() * g3() + (interleave ? 4 : 1) * ((t[0] * g[1] + t[1]) * g[2] + t[2]);
  }
};

// Whether the texel variant interleaves a batch: one layout pass writing each element once,
// instead of four shifted copies (on lavapipe that pass cost as much as a third of a training
// step), bought with the padding of the batch to a multiple of 4, whose columns are computed
// and dropped: worth it when the padding is at most an eighth of the batch (22 = 2 objects x 11
// views or pairs: 2 padding columns).
bool interleaves(int64_t batch) { return batch >= 4 && (round4(batch) - batch) * 8 <= batch; }

// A GEMM of the implicit core: M x K weights (gathered into A, row length lda), B read at
// table row starts, C through the grid map (or dense, split over K).
struct Pass {
  int64_t M = 0, N = 0, K = 0, lda = 0;
  std::vector<int32_t> a_index;  // gather table for A (M x lda), -1 = 0
  // Where A comes from: gathered by the table, or the weight itself when the table is the
  // identity (stored M x K) or its transpose (stored K x M, read with TRANS_A): no gather.
  enum class ASource { Gather, Weight, WeightTransposed } a_source = ASource::Gather;
  std::vector<int32_t> b_start;  // row (column with trans_b) starts of op(B), in elements
  bool trans_b = false, grid = true, interleaved = false;  // interleaved: B's layout and the store map's columns
  // The texel variant's grid-stored passes compute only the column groups (texels of B's layout)
  // that hold a stored grid point (compact_columns()): each group's texel column, -1 for one
  // that stores nothing (merged phases padded to one length).
  std::vector<int32_t> groups;
  // The texel variant's weight pass: the K texels that hold an output's gradient, the K loop's
  // steps (gemm_maps.glsl's K_LIST); the others are the grid's zero padding in A.
  std::vector<int32_t> k_texels;
  bool k_list = false;
  // plan_point_columns()'s forward: a column a start of its own in B's layout, the K steps
  // listed (K_LIST) at offsets from it, A read step by step (gemm_maps.glsl's A_DENSE).
  bool point_columns = false;
  // A's texel of step j is its j-th (gemm_maps.glsl's A_DENSE): plan_point_columns()'s forward,
  // and a weight pass that reads gy where it lies (plan()).
  bool a_dense = false;
  // Each column group is four consecutive elements of C's rows, from an element offset that is
  // a multiple of 4 when C's is: stored as a vec4 through the grid map (plan_pointwise(), and
  // forwards not interleaved whose output rows are whole texels).
  bool vec4_groups = false;
  int64_t split = 1, k_chunk = 0;  // k_chunk: elements of K a split-K slice, or entries of k_texels
  int64_t phases = 1;  // > 1: the stride phases of a backward-data pass in one dispatch (merge_phases())
  std::array<uint32_t, 3> reach{};  // the products that land inside, per axis (gemm_maps.glsl's REACH_*)
  uint32_t tap_steps = 0;           // a forward's steps a channel, with reach (gemm_maps.glsl's TAP_STEPS)
  ConvPush push{};
  Tensor a_index_t, b_start_t;
};

Tensor int_tensor(Context& ctx, const std::vector<int32_t>& v) {
  std::vector<float> bits(std::max<size_t>(v.size(), 1));
  for (size_t i = 0; i < v.size(); ++i) bits[i] = std::bit_cast<float>(v[i]);
  return Tensor::from(ctx, {int64_t(bits.size())}, bits);
}

}  // namespace

struct Conv::Impl {
  Context& ctx;
  ConvSpec spec;
  Shape in_shape, out_shape, w_shape;
  GemmVariant variant;
  Geometry g;  // of the equivalent convolution
  Layout x_layout, gy_phase_layout, gy_dense_layout;
  Pass fwd, wgt;
  std::vector<Pass> bwd;  // one per stride phase, or one for all (merge_phases())
  bool bwd_zero_first = false;
  Tensor scratch_x, scratch_gy, scratch_w, scratch_partial;
  mutable BufferRange x_layout_of;  // the tensor scratch_x last received the layout of
  // Backward-data as a scatter instead of phases (plan_scatter()): one GEMM into every tap's
  // contribution, scratch_cols, summed onto the input grid by col2im.comp.
  bool use_scatter = false;
  Layout scatter_layout;
  Pass scatter;
  Tensor scratch_cols;
  // The weight and data passes on small grids by conv_small.comp (plan_small()): its axes'
  // constants, 0 where the passes take the GEMM core.
  std::array<uint32_t, 3> small_axes{};
  // The forward's layout of x where plan_point_columns() lays it out channels-last (scratch_x
  // keeps the weight pass's).
  Layout xc_layout;
  Tensor scratch_xc;
  // All three passes read x and gy as they are (plan_pointwise(), pointwise_stride()).
  bool pointwise = false;

  bool texel() const { return variant == GemmVariant::Texel; }
  bool compact(const Pass& pass) const { return texel() && pass.grid && !pass.point_columns; }  // compact_columns() planned it
  TexelBlock block(const Pass& pass) const {
    return texel_block(pass.M, pass.N, pass.K, pass.a_source == Pass::ASource::WeightTransposed, ctx.profile().subgroup_size);
  }
  void plan();
  void plan_small();
  // A weight gradient larger than a storage binding (the paper decoder's first layer: 2048 x
  // 512 x 64 floats, 256 MiB against lavapipe's 128) is computed in slices of its rows, each
  // bound on its own: the rows a slice, and rows r0 .. r0 + rows of gw.
  int64_t gw_slice_rows() const;
  Tensor gw_slice(const Tensor& gw, int64_t r0, int64_t rows) const;
  // conv_small.comp's operands: R (x or w) and gy as texels, C (gw or gx), the bias (bound to C
  // when there is none) and its push constants.
  struct SmallArgs {
    AlignedArg r, gy, c, bias_arg;
    bool reads_c = false, bias = false;
    std::array<int32_t, 9> push{};
  };
  void small_pass(Recorder& rec, uint32_t mode, const SmallArgs& a) const;
  bool small_weight(Recorder& rec, const Tensor& x, const Tensor& gy, const Tensor& gw, bool accumulate) const;
  bool small_data(Recorder& rec, const Tensor& gy, const Tensor& w, const Tensor& bias, const Tensor& gx) const;
  void compact_columns(Pass& pass, const Layout& l, const Axes& lo, const Axes& box) const;
  void finish(Pass& pass, Layout& b_layout);
  void merge_phases(std::vector<Pass>& phases, Layout& b_layout);
  bool plan_scatter(int64_t limit);
  void plan_forward_reach(const Layout& X);
  bool plan_point_columns();
  void plan_pointwise(Pass& pass, int64_t M, int64_t K);
  int64_t pointwise_stride() const;
  Tensor direct_operand(Recorder& rec, const Tensor& t, int64_t channels, int64_t stride, const Tensor& scratch) const;
  // gy at its own sample stride (a pointwise backward-data's, a batch-1 scatter's or weight pass's).
  Tensor gy_as_is(Recorder& rec, const Tensor& gy) const { return direct_operand(rec, gy, g.cout, g.cout * prod(g.out), scratch_gy); }
  std::array<uint32_t, 3> reach_masks() const;
  void col2im(Recorder& rec, const Tensor& gx, const Tensor& bias) const;
  void to_read_units(std::vector<int32_t>& starts, const Layout& b_layout) const;
  std::string shapes() const;
  void check(const char* pass, const char* what, const Tensor& t, const Shape& want) const;

  void regrid(Recorder& rec, const Layout& l, const Tensor& src, const Tensor& dst) const;
  void run(Recorder& rec, const Pass& pass, const Tensor& w, const Tensor& b_operand, const Tensor& c, const Tensor& bias,
           float beta) const;
  void core(Recorder& rec, const std::string& stem, const Pass& pass, uint32_t ta, uint32_t grid, uint32_t bias,
            std::initializer_list<Arg> args, const ConvPush& push) const;
  void eq_forward(Recorder& rec, const Tensor& x, const Tensor& w, const Tensor& bias, const Tensor& y) const;
  void eq_backward(Recorder& rec, const Tensor& gy, const Tensor& w, const Tensor& bias, const Tensor& gx) const;
  void eq_weight(Recorder& rec, const Tensor& x, const Tensor& gy, const Tensor& gw, bool accumulate, bool unchanged) const;
  void lay_out_x(Recorder& rec, const Tensor& x) const;
};

std::string Conv::Impl::shapes() const {
  return spec.describe() + " on " + shape_string(in_shape) + " -> " + shape_string(out_shape);
}

void Conv::Impl::check(const char* pass, const char* what, const Tensor& t, const Shape& want) const {
  if (!t.defined()) fail(std::string(spec.transposed ? "conv_transpose" : "conv") + " " + pass, std::string(what) + " is undefined");
  if (t.shape() != want)
    fail(std::string(spec.transposed ? "conv_transpose" : "conv") + " " + pass,
         std::string(what) + " is " + shape_string(t.shape()) + ", expected " + shape_string(want) + " (" + shapes() + ")");
}

// The tables of all three passes, from the equivalent convolution's geometry.
void Conv::Impl::plan() {
  const Geometry& G = g;
  const int64_t taps = prod(G.k);

  // Forward: out[o] = sum_k w[k] x[s o - p + d k]. With x padded by p and split by phase,
  // element s o + d k is phase (d k) % s at grid point o + (d k) / s.
  Layout& X = x_layout;
  const bool interleave = texel() && interleaves(G.batch);
  X.s = G.s, X.pad = G.p, X.extent = G.in, X.channels = G.cin, X.batch = G.batch;
  X.interleave = interleave, X.shift4 = texel() && !interleave;
  for (int a = 0; a < 3; ++a) X.g[a] = (G.in[a] + 2 * G.p[a] + G.s[a] - 1) / G.s[a];
  if (X.shift4) X.g[2] = round4(X.g[2]);  // rows of whole texels: regrid() lays them out a texel at a time
  X.cs = prod(X.s) * X.slots() * X.g3();
  Axes tmax{};
  for (int a = 0; a < 3; ++a) tmax[a] = G.d[a] * (G.k[a] - 1) / G.s[a];
  X.len = round4(G.cin * X.cs + X.offset(0, {}, tmax) + 4);

  fwd.M = G.cout, fwd.K = G.cin * taps, fwd.N = X.slots() * X.g3(), fwd.lda = round4(fwd.K), fwd.interleaved = interleave;
  fwd.a_index.assign(size_t(fwd.M * fwd.lda), -1);
  for (int64_t m = 0; m < fwd.M; ++m)
    for (int64_t k = 0; k < fwd.K; ++k) fwd.a_index[size_t(m * fwd.lda + k)] = int32_t(m * fwd.K + k);
  for (int64_t ci = 0; ci < G.cin; ++ci)
    for (int64_t t = 0; t < taps; ++t) {
      Axes ka = G.tap_axes(t), ph, off;
      for (int a = 0; a < 3; ++a) ph[a] = G.d[a] * ka[a] % G.s[a], off[a] = G.d[a] * ka[a] / G.s[a];
      fwd.b_start.push_back(int32_t(X.offset(ci, ph, off)));
    }
  fwd.push.g3 = int32_t(X.g3()), fwd.push.g2 = int32_t(X.g[1] * X.g[2]), fwd.push.g1 = int32_t(X.g[2]);
  for (int a = 0; a < 3; ++a) fwd.push.mul[a] = 1, fwd.push.add[a] = 0, fwd.push.lim[a] = int32_t(G.out[a]);
  fwd.push.om = int32_t(prod(G.out)), fwd.push.ob = int32_t(G.cout * prod(G.out));
  fwd.push.oz = int32_t(G.out[1] * G.out[2]), fwd.push.oy = int32_t(G.out[2]), fwd.push.ox = 1, fwd.push.batch = int32_t(G.batch);
  wgt.b_start = fwd.b_start;  // the weight pass reads x at the same offsets (below)
  pointwise = texel() && taps == 1 && prod(G.s) == 1 && G.p == Axes{0, 0, 0} && prod(G.out) % 4 == 0;
  if (pointwise) {
    plan_pointwise(fwd, G.cout, G.cin);
  } else {
    if (compact(fwd)) compact_columns(fwd, X, {0, 0, 0}, G.out);  // output o is grid point o
    plan_forward_reach(X);
    // Not interleaved, a column group is four points of a row of x's layout (rows of whole
    // texels), the same four of the output's row when that is whole texels too: each all stored
    // or none, side by side, from a multiple of 4. (Stored an element at a time, the outputs of
    // the paper's first layer, K = 27, were half its forward.)
    fwd.vec4_groups = texel() && !interleave && G.out[2] % 4 == 0 && X.g[2] % 4 == 0 && fwd.reach[2] == 0;
    if (!plan_point_columns()) finish(fwd, X);
  }

  // Backward-data: x[i] gets w[k] gy[o] where i + p = s o + d k. Per phase r of i + p the
  // taps with (d k) % s == r contribute gy[j - t_k], j = (i + p) / s, t_k = (d k - r) / s:
  // a stride-1 correlation of gy padded by max t_k in front, one per phase.
  Layout& Y = gy_phase_layout;
  Y.pad = tmax, Y.extent = G.out, Y.channels = G.cout, Y.batch = G.batch;
  Y.interleave = interleave, Y.shift4 = texel() && !interleave;
  for (int a = 0; a < 3; ++a) Y.g[a] = std::max(G.out[a], (G.in[a] - 1 + G.p[a]) / G.s[a] + 1) + tmax[a];
  if (Y.shift4) Y.g[2] = round4(Y.g[2]);
  Y.cs = Y.slots() * Y.g3();
  Y.len = round4(G.cout * Y.cs + Y.offset(0, {}, tmax) + 4);
  const int64_t phases = prod(G.s);
  for (int64_t r = 0; r < phases; ++r) {
    const Axes ra{r / (G.s[1] * G.s[2]), r / G.s[2] % G.s[1], r % G.s[2]};
    std::vector<int64_t> ktaps;
    for (int64_t t = 0; t < taps; ++t) {
      Axes ka = G.tap_axes(t);
      bool in_phase = true;
      for (int a = 0; a < 3; ++a) in_phase = in_phase && G.d[a] * ka[a] % G.s[a] == ra[a];
      if (in_phase) ktaps.push_back(t);
    }
    if (ktaps.empty()) {  // these inputs see no tap: their gradient is zero
      bwd_zero_first = true;
      continue;
    }
    Pass pass;
    pass.M = G.cin, pass.K = G.cout * int64_t(ktaps.size()), pass.N = Y.slots() * Y.g3(), pass.lda = round4(pass.K);
    pass.interleaved = interleave;
    pass.a_index.assign(size_t(pass.M * pass.lda), -1);
    for (int64_t ci = 0; ci < G.cin; ++ci)
      for (int64_t co = 0; co < G.cout; ++co)
        for (size_t j = 0; j < ktaps.size(); ++j)
          pass.a_index[size_t(ci * pass.lda + co * int64_t(ktaps.size()) + int64_t(j))] = int32_t((co * G.cin + ci) * taps + ktaps[j]);
    for (int64_t co = 0; co < G.cout; ++co)
      for (int64_t t : ktaps) {
        Axes ka = G.tap_axes(t), off;
        for (int a = 0; a < 3; ++a) off[a] = tmax[a] - (G.d[a] * ka[a] - ra[a]) / G.s[a];
        pass.b_start.push_back(int32_t(Y.offset(co, {}, off)));
      }
    pass.push.g3 = int32_t(Y.g3()), pass.push.g2 = int32_t(Y.g[1] * Y.g[2]), pass.push.g1 = int32_t(Y.g[2]);
    for (int a = 0; a < 3; ++a)
      pass.push.mul[a] = int32_t(G.s[a]), pass.push.add[a] = int32_t(ra[a] - G.p[a]), pass.push.lim[a] = int32_t(G.in[a]);
    pass.push.om = int32_t(prod(G.in)), pass.push.ob = int32_t(G.cin * prod(G.in));
    pass.push.oz = int32_t(G.in[1] * G.in[2]), pass.push.oy = int32_t(G.in[2]), pass.push.ox = 1, pass.push.batch = int32_t(G.batch);
    if (compact(pass)) {  // the grid points j with 0 <= s j + r - p < in
      Axes lo, hi;
      for (int a = 0; a < 3; ++a) {
        const int64_t mul = G.s[a], add = ra[a] - G.p[a];
        auto floor_div = [](int64_t n, int64_t d) { return n >= 0 ? n / d : -((-n + d - 1) / d); };
        lo[a] = std::max<int64_t>(0, -floor_div(add, mul));
        hi[a] = std::min<int64_t>(Y.g[a], floor_div(G.in[a] - 1 - add, mul) + 1);
      }
      compact_columns(pass, Y, lo, Axes{hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
    }
    bwd.push_back(std::move(pass));
  }
  // The scatter instead of the stride phases where its cols is no larger than the weights they
  // gather; at stride 1, one phase, where cols is no larger than gy's layout (one of its four
  // shifted copies): the paper's first layer (3 channels) has 27 x 228^2 floats of cols against
  // 64 x 230 x 232 a copy, and its backward-data went from 32.6-34.1 to 8.3-8.5 ms
  // (bench/RESULTS.md). Not for a kernel of one tap, whose cols would be gx itself: linear
  // layers' (1x1 grids) backward-data ran slower through col2im.
  int64_t gathered = 0;
  for (const Pass& q : bwd) gathered += q.M * q.lda;
  if (pointwise)
    plan_pointwise(bwd.front(), G.cin, G.cout);
  else if (plan_scatter(phases > 1 ? gathered : taps > 1 ? Y.len : 0))
    bwd.clear(), bwd_zero_first = false;
  else
    merge_phases(bwd, Y);

  // Backward-weight: gw[co][ci, k] = sum over (b, o) of gy[b][co][o] x[b][ci][s o - p + d k]:
  // K runs over the forward grid, gy laid out densely on it (zero off the outputs), and
  // column (ci, k) of op(B) starts where the forward's row (ci, k) did.
  Layout& D = gy_dense_layout;
  D.g = X.g, D.extent = G.out, D.channels = G.cout, D.batch = G.batch, D.interleave = interleave;
  D.cs = round4(D.slots() * X.g3());
  D.len = G.cout * D.cs;
  wgt.M = G.cout, wgt.N = G.cin * taps, wgt.K = D.slots() * X.g3(), wgt.lda = D.cs;
  wgt.trans_b = true, wgt.grid = false;
  // Only the grid points that are outputs carry a gradient: on a small grid the rest is most
  // of K (8 of 27 points from 2^3 outputs of a 4^3 input, 64 of 125 from 4^3), so the texel
  // variant steps through a list of the texels that hold one.
  wgt.k_list = texel();
  if (wgt.k_list) {
    std::vector<bool> used(size_t(wgt.K + 3) / 4, false);
    for (int64_t b = 0; b < G.batch; ++b)
      for (int64_t z = 0; z < G.out[0]; ++z)
        for (int64_t y = 0; y < G.out[1]; ++y)
          for (int64_t x = 0; x < G.out[2]; ++x) {
            const int64_t point = (z * X.g[1] + y) * X.g[2] + x;
            used[size_t((interleave ? b / 4 * 4 * X.g3() + 4 * point + b % 4 : b * X.g3() + point) / 4)] = true;
          }
    for (size_t t = 0; t < used.size(); ++t)
      if (used[t]) wgt.k_texels.push_back(int32_t(t));
    // Along x the products that land inside are known when the pipeline is made where each K
    // texel is the first four points of a row (not interleaved, rows are whole texels; one
    // texel a row holds every output) and each column group's four taps run along x (kx
    // divides 4): the rest multiply the input's zero padding or a zero of gy's dense layout and
    // are not computed (gemm_maps.glsl's reaches()).
    // The paper decoder's first layer computes 6 of 16 then: with 64-bit stores (store64.glsl)
    // 102-113 -> 86-87 ms; with 32-bit stores, which were half its time, no faster
    // (bench/RESULTS.md).
    if (!interleave && G.out[2] <= 4 && 4 % G.k[2] == 0 && taps % 4 == 0 && G.d[2] == 1)
      wgt.reach = {0, 0, reach_masks()[2]};
    // At batch 1 with output rows of whole texels the list's step j is texel j of gy itself: A
    // is gy where it lies (eq_weight()), not its dense layout. The paper's first layer wrote
    // 3.4 M floats of that layout to read 3.3 M, most of its weight pass (bench/RESULTS.md).
    if (!pointwise && G.batch == 1 && G.out[2] % 4 == 0) wgt.lda = prod(G.out), wgt.a_dense = true;
  }
  if (pointwise) {  // gy's rows and x's columns where they lie, samples pointwise_stride() apart (eq_weight())
    const int64_t P = prod(G.out), S = pointwise_stride();
    wgt.K = G.batch * S, wgt.lda = P, wgt.reach = {};
    wgt.b_start.clear(), wgt.k_texels.clear();
    for (int64_t ci = 0; ci < G.cin; ++ci) wgt.b_start.push_back(int32_t(ci * P));
    for (int64_t b = 0; b < G.batch; ++b)
      for (int64_t p0 = 0; p0 < P; p0 += 4) wgt.k_texels.push_back(int32_t((b * S + p0) / 4));
  }
  // Split K over workgroups when the output alone would leave the device idle; slices of 64
  // elements (16 texels) at least.
  const int64_t bm = texel() ? block(wgt).rows() : kTiledBlock;
  const int64_t bn = texel() ? block(wgt).columns() : kTiledBlock;
  const int64_t groups = ((wgt.M + bm - 1) / bm) * ((wgt.N + bn - 1) / bn);
  const int64_t want = ctx.profile().type == DeviceType::Cpu ? 16 : 256;
  const int64_t k_len = wgt.k_list ? int64_t(wgt.k_texels.size()) : wgt.K, unit = wgt.k_list ? 16 : 64;
  wgt.split = std::clamp<int64_t>((want + groups - 1) / groups, 1, std::max<int64_t>(1, k_len * (64 / unit) / 512));
  wgt.k_chunk = ((k_len + wgt.split - 1) / wgt.split + unit - 1) / unit * unit;
  wgt.split = (k_len + wgt.k_chunk - 1) / wgt.k_chunk;
  finish(wgt, X);
  plan_small();

  // A pointwise plan lays nothing out: its scratch holds at most a copy of x or gy at the weight
  // pass's sample stride (direct_operand()).
  const int64_t pointwise_floats = G.batch * pointwise_stride();
  scratch_x = Tensor::empty(ctx, {pointwise ? pointwise_floats : X.floats()});
  if (xc_layout.channels_last) scratch_xc = Tensor::empty(ctx, {xc_layout.floats()});
  // gy's layouts that the passes lay out: the stride phases' (not with the scatter), the
  // scatter's, and the weight pass's dense one, or with A_DENSE a copy of gy for a view that
  // does not start on a texel (direct_operand()).
  const int64_t phase_floats = use_scatter ? 0 : Y.floats(), scatter_floats = use_scatter ? scatter_layout.floats() : 0;
  const int64_t weight_floats = wgt.a_dense ? G.cout * prod(G.out) : D.floats();
  scratch_gy = Tensor::empty(ctx, {pointwise ? pointwise_floats : std::max({phase_floats, scatter_floats, weight_floats})});
  int64_t wfloats = fwd.M * fwd.lda;
  for (const Pass& p : bwd) wfloats = std::max(wfloats, p.phases * p.M * p.lda);
  if (use_scatter) wfloats = std::max(wfloats, scatter.M * scatter.lda);  // gathered when M is not whole texels
  scratch_w = Tensor::empty(ctx, {wfloats});
  if (wgt.split > 1) scratch_partial = Tensor::empty(ctx, {wgt.split * wgt.M * wgt.N});
}

// A pointwise convolution (every kernel size 1, stride 1, no padding) on grids of whole
// texels, in the texel variant: its passes read x and gy where they lie, with no layout pass
// (the weight pass: pointwise_stride()). Sample b's P points of channel c start at (b C + c) P,
// so a column group of four points of a sample is one texel of the tensor: the group table
// (COMPACT) lists them, the rows start at c P, and the grid map sees a sample as a row of C P
// points whose first P are stored. The layout passes around these products were most of their time: the decoder's
// 1x1 from 8 channels at 32^3 wrote 25 MB of layout to read 23 (bench/RESULTS.md). `pass`
// keeps its A table (M x lda, the weights); M rows from K channels of B. A group's four
// outputs lie side by side too, stored as one vec4 (8 rows of scalar stores, one lane at a time
// on llvmpipe, were most of the decoder's 1x1 backward-data).
void Conv::Impl::plan_pointwise(Pass& pass, int64_t M, int64_t K) {
  const int64_t P = prod(g.out), B = g.batch;
  pass.N = B * P, pass.interleaved = false, pass.vec4_groups = true;
  pass.b_start.clear(), pass.groups.clear();
  for (int64_t c = 0; c < K; ++c) pass.b_start.push_back(int32_t(c * P));
  for (int64_t b = 0; b < B; ++b)
    for (int64_t p0 = 0; p0 < P; p0 += 4) pass.groups.push_back(int32_t((b * K * P + p0) / 4));
  ConvPush& q = pass.push;
  q.g3 = q.g2 = q.g1 = int32_t(K * P);  // a sample's row; its point p at x = p
  for (int a = 0; a < 3; ++a) q.mul[a] = 1, q.add[a] = 0, q.lim[a] = a == 2 ? int32_t(P) : 1;
  q.om = int32_t(P), q.ob = int32_t(M * P), q.oz = q.oy = 0, q.ox = 1, q.batch = int32_t(B);
  Layout direct;
  direct.len = B * K * P;
  finish(pass, direct);
}

// The weight pass of a pointwise convolution reads gy's rows and x's columns at the same
// offsets, one list of K texels for both: its samples must lie as far apart in each, the larger
// of the two tensors' sample sizes (the smaller is copied so, eq_weight()).
int64_t Conv::Impl::pointwise_stride() const { return std::max(g.cin, g.cout) * prod(g.out); }

// An operand read where it lies (a pointwise pass's; gy in a batch-1 scatter or weight pass),
// with `channels` channels on the output grid: t itself where it starts on a whole texel and its
// samples lie `stride` apart (or it has one), else its copy in `scratch` so laid out.
Tensor Conv::Impl::direct_operand(Recorder& rec, const Tensor& t, int64_t channels, int64_t stride, const Tensor& scratch) const {
  const int64_t n = channels * prod(g.out);
  if ((g.batch == 1 || n == stride) && aligned_arg(t, Access::Read, BindingKind::Texel).offset % 4 == 0) return t;
  const Tensor c = scratch.slice(0, g.batch * stride);
  copy2d(rec, t, c, {uint32_t(g.batch), uint32_t(n), uint32_t(g.batch), uint32_t(n), uint32_t(n), uint32_t(stride), 0, 0, 0.0f});
  return c;
}

// Backward-data as a scatter: cols[(ci, k)][(b, o)] = sum over co of w[co][ci][k] gy[b][co][o],
// one GEMM whose A is the weight as stored (K x M: no gather) and whose B is gy laid out
// without padding or phases, then col2im.comp adds up each input's taps. The MACs are those of
// the stride phases (they multiply the padding of small grids, the scatter computes the taps
// that fall outside the input); the intermediate is cols instead of the gathered weights, so
// a strided pass takes the scatter when cols is no larger than those (`limit`; plan() says
// where a pass of stride 1 takes it). At batch 1 on a grid of whole texels gy's layout is gy
// itself, read where it lies (eq_backward()). The decoder's transposed
// convolution from 2^3 does (0.8 M floats of cols against 1 M of weights: its forward went from
// 20.0-20.6 to 15.2-17.1 ms, bench/RESULTS.md), the one from 4^3 does not (6.3 M against 0.5 M:
// 49 against 58 ms), and the paper decoder's first layer, whose gathered weights could not be
// bound at all, runs.
bool Conv::Impl::plan_scatter(int64_t limit) {
  const Geometry& G = g;
  const int64_t taps = prod(G.k);
  Layout& S = scatter_layout;
  S.extent = G.out, S.g = G.out, S.channels = G.cout, S.batch = G.batch;
  S.interleave = texel() && interleaves(G.batch);
  S.cs = S.interleave ? S.slots() * S.g3() : round4(S.batch * S.g3());  // rows start on whole texels
  S.len = G.cout * S.cs;
  const int64_t M = G.cin * taps, N = S.slots() * S.g3();
  // col2im.comp takes dilation 1 and reads cols through one texel view.
  const bool fits = G.d[0] == 1 && G.d[1] == 1 && G.d[2] == 1 && uint64_t(M * N) <= ctx.profile().max_texel_buffer_elements &&
                    M * N * 4 <= int64_t(64) << 20;
  if (!fits || M * N > limit) return false;
  Pass& P = scatter;
  P.M = M, P.K = G.cout, P.N = N, P.lda = round4(P.K);
  P.trans_b = false, P.grid = false;  // C dense: col2im reads it in the layout of B
  // A is the weight as stored (K x M): read in place, or gathered where the texel variant
  // needs whole texels of M and M is not a multiple of 4.
  if (!texel() || P.M % 4 == 0) {
    P.a_source = Pass::ASource::WeightTransposed;
  } else {
    P.a_index.assign(size_t(P.M * P.lda), -1);
    for (int64_t m = 0; m < P.M; ++m)
      for (int64_t k = 0; k < P.K; ++k) P.a_index[size_t(m * P.lda + k)] = int32_t(k * P.M + m);  // w[co = k][m]
  }
  for (int64_t co = 0; co < G.cout; ++co) P.b_start.push_back(int32_t(S.offset(co, {}, {0, 0, 0})));
  // With lanes along K, a block of whole runs of taps holds every column: the products that land
  // outside the input are known per block row and column, and skipped. The paper decoder's first
  // layer (k4 s2 p1 from 2^3 at batch 1) has 58% of them: its forward went from 54.5-55.9 to
  // 35.0-37.2 ms with the taller block this allows (texel_block(); bench/RESULTS.md); what is
  // left is its 268 MB of weight texel reads.
  const TexelBlock t = block(P);
  if (texel() && !S.interleave && t.lanes_k && t.tm % taps == 0 && t.columns() >= P.N) P.reach = reach_masks();
  finish(P, S);
  scratch_cols = Tensor::empty(ctx, {M * N});
  use_scatter = true;
  return true;
}

// The forward's products that multiply the input's zero padding, skipped (gemm_maps.glsl's
// REACH_* with TAP_STEPS) where lanes along K can take whole channels, so that every lane has
// the same taps at each step, and the block's columns are the output box row by row, a texel a
// row: batch 1 or a few samples on a small grid, as the backward-data of the paper decoder's
// first layer (58% of its products, each adding exactly 0 with finite weights: 51.0-52.1 ms ->
// 30.1-30.9, bench/RESULTS.md).
void Conv::Impl::plan_forward_reach(const Layout& X) {
  const Geometry& G = g;
  const int64_t taps = prod(G.k);
  const TexelBlock t = block(fwd);  // A is the weight as stored (taps % 4 == 0 makes lda == K)
  // (Not interleaved, the texel layout's rows are whole texels: regrid()'s shifted copies.)
  if (!texel() || X.interleave || !t.lanes_k || taps % 4 || t.columns() < fwd.N || G.out[2] > 4) return;
  for (int a = 0; a < 3; ++a)
    if (G.d[a] != 1) return;
  std::vector<int32_t> rows;  // one texel a row of the output box, samples outer
  for (int64_t b = 0; b < X.batch; ++b)
    for (int64_t z = 0; z < G.out[0]; ++z)
      for (int64_t y = 0; y < G.out[1]; ++y) rows.push_back(int32_t((b * X.g3() + (z * X.g[1] + y) * X.g[2]) / 4));
  if (rows != fwd.groups) return;
  fwd.reach = reach_masks();
  if (fwd.reach[2]) fwd.tap_steps = uint32_t(taps / 4);
}

// The forward with a column for each output point and every tap at one offset from the
// column's start in B's layout (the K loop's list of texels: K_LIST with A_DENSE). The shifted
// layout's columns come four consecutive points of a row a texel, so a row whose length is not
// a multiple of 4 computes its last texel whole: the paper's conv3d at batch 1 (rows of 9
// outputs) computed 972 columns for 729, and a 1x1 grid four columns a sample. Here a step
// reads, for each column, four elements of K that lie side by side:
// - four taps along x (a kernel 4 wide at stride and dilation 1 along x): from the shifted
//   layout itself, the steps (channel, z tap, y tap) starting on whole texels, A the weight as
//   stored;
// - otherwise four channels at one tap: x laid out channels-last (regrid.comp's
//   CHANNELS_LAST, the channels padded to a multiple of 4), the steps (tap, channels), the
//   weights gathered into that order.
// Taken by the texel variant, not interleaved and where no products are skipped (REACH),
// when the products it computes are at most 8/9 of the shifted layout's.
bool Conv::Impl::plan_point_columns() {
  const Geometry& G = g;
  if (!texel() || x_layout.interleave || fwd.reach[2] != 0) return false;
  const int64_t taps = prod(G.k), cp = round4(G.cin), points = prod(G.out);
  const bool x_taps = G.k[2] == 4 && G.s[2] == 1 && G.d[2] == 1;
  const int64_t k_work = x_taps ? fwd.K : taps * cp;
  if (double(G.batch * points) * double(k_work) * 9 > double(fwd.N) * double(round4(fwd.K)) * 8) return false;
  Layout& L = x_taps ? x_layout : xc_layout;
  if (!x_taps) {
    L.channels_last = true, L.channels = G.cin, L.batch = G.batch, L.pad = G.p, L.extent = G.in, L.cs = cp;
    for (int a = 0; a < 3; ++a) L.g[a] = G.in[a] + 2 * G.p[a];
    L.len = G.batch * L.g3() * cp;
  }
  Pass P;
  P.M = G.cout, P.K = k_work, P.N = G.batch * points, P.lda = k_work;
  P.trans_b = true, P.k_list = true, P.point_columns = true, P.a_dense = true;
  P.vec4_groups = G.out[2] % 4 == 0;  // four consecutive output points of a row a column group
  // The starts: column (b, o) reads x[b] from grid point o on (the channels-last grid is not
  // split into stride phases: s o there).
  for (int64_t b = 0; b < G.batch; ++b)
    for (int64_t z = 0; z < G.out[0]; ++z)
      for (int64_t y = 0; y < G.out[1]; ++y)
        for (int64_t x = 0; x < G.out[2]; ++x)
          P.b_start.push_back(int32_t(x_taps ? b * L.g3() + L.offset(0, {}, {z, y, x})
                                             : b * L.g3() * cp + L.offset(0, {}, {G.s[0] * z, G.s[1] * y, G.s[2] * x})));
  if (x_taps) {
    P.a_source = Pass::ASource::Weight;
    for (int64_t c = 0; c < G.cin; ++c)
      for (int64_t t = 0; t < taps; t += 4) {  // x taps 0 .. 3 of the stride-phase split layout
        const Axes ka = G.tap_axes(t);
        const Axes ph{G.d[0] * ka[0] % G.s[0], G.d[1] * ka[1] % G.s[1], 0}, off{G.d[0] * ka[0] / G.s[0], G.d[1] * ka[1] / G.s[1], 0};
        P.k_texels.push_back(int32_t(L.offset(c, ph, off) / 4));  // rows of whole texels
      }
  } else {
    P.a_index.assign(size_t(P.M * P.lda), -1);
    for (int64_t m = 0; m < P.M; ++m)
      for (int64_t t = 0; t < taps; ++t)
        for (int64_t c = 0; c < G.cin; ++c) P.a_index[size_t(m * P.lda + t * cp + c)] = int32_t((m * G.cin + c) * taps + t);
    for (int64_t t = 0; t < taps; ++t) {
      const Axes ka = G.tap_axes(t);
      const int64_t at = L.offset(0, {}, {G.d[0] * ka[0], G.d[1] * ka[1], G.d[2] * ka[2]}) / 4;
      for (int64_t q = 0; q < cp / 4; ++q) P.k_texels.push_back(int32_t(at + q));
    }
  }
  P.push = fwd.push;  // the grid map of the outputs, its columns now every output point
  P.push.g3 = int32_t(points), P.push.g2 = int32_t(G.out[1] * G.out[2]), P.push.g1 = int32_t(G.out[2]);
  finish(P, L);
  // The core zeroes the elements of a step past K (a partial last step); here k = 4 x B's
  // texel, and no step is partial.
  P.push.K = int32_t(L.floats());
  fwd = std::move(P);
  return true;
}

// gemm_maps.glsl's REACH_Z, _Y, _X: bit 8 + k g + o of axis a set when tap k from output point o
// lands inside the input (s o - p + k in [0, in)); all 0 where an axis does not fit the bits.
std::array<uint32_t, 3> Conv::Impl::reach_masks() const {
  std::array<uint32_t, 3> r{};
  for (int a = 0; a < 3; ++a) {
    const int64_t k = g.k[a], n = g.out[a];
    if (k > 15 || n > 15 || k * n > 24) return {};
    r[size_t(a)] = uint32_t(k | n << 4);
    for (int64_t kk = 0; kk < k; ++kk)
      for (int64_t o = 0; o < n; ++o) {
        const int64_t x = g.s[a] * o - g.p[a] + kk;
        if (x >= 0 && x < g.in[a]) r[size_t(a)] |= 1u << (8 + kk * n + o);
      }
  }
  return r;
}

void Conv::Impl::col2im(Recorder& rec, const Tensor& gx, const Tensor& bias) const {
  const bool il = scatter_layout.interleave;
  AlignedArg c = texel_arg(scratch_cols, il ? BindingKind::Texel : BindingKind::TexelScalar), d = aligned_arg(gx, Access::Write);
  AlignedArg b = bias.defined() ? aligned_arg(bias, Access::Read) : d;
  struct {
    FastDivisor div_x, div_y, div_z, div_c;
    int32_t total, channels, n_cols, g3;
    int32_t in[3], grid[3], p[3];
    int32_t cols_off, dst_off, bias_off, batch;
  } p{};
  // Interleaved, an invocation sums four samples: it counts results of groups of four.
  p.total = int32_t(il ? scatter_layout.slots() / 4 * (gx.numel() / g.batch) : gx.numel());
  p.channels = int32_t(g.cin), p.n_cols = int32_t(scatter.N), p.g3 = int32_t(scatter_layout.g3()), p.batch = int32_t(g.batch);
  for (int a = 0; a < 3; ++a)
    p.in[a] = int32_t(g.in[a]), p.grid[a] = int32_t(g.out[a]), p.p[a] = int32_t(g.p[a]);
  p.cols_off = int32_t(c.offset), p.dst_off = int32_t(d.offset), p.bias_off = int32_t(b.offset);
  p.div_x = fast_divisor(uint32_t(g.in[2])), p.div_y = fast_divisor(uint32_t(g.in[1])), p.div_z = fast_divisor(uint32_t(g.in[0]));
  p.div_c = fast_divisor(uint32_t(g.cin));
  auto grid = grid_1d(ctx, uint64_t(p.total), 256);
  rec.dispatch(pipeline(ctx, "col2im", "col2im", {il ? BindingKind::Texel : BindingKind::TexelScalar, BindingKind::Storage, BindingKind::Storage},
                        {256, il ? 1u : 0u, bias.defined() ? 1u : 0u, uint32_t(g.k[0]), uint32_t(g.k[1]), uint32_t(g.k[2]),
                         uint32_t(g.s[0]), uint32_t(g.s[1]), uint32_t(g.s[2])},
                        sizeof p),
               {c.arg, d.arg, b.arg}, p, grid.x, grid.y);
}

// A pass of the texel variant over the column groups (texels of its B layout) that hold a grid
// point of the box [lo, lo + box), the points it stores (gemm_maps.glsl's COMPACT): the padded
// grid has many more at batch 1 (12^3 points for the 9^3 outputs of the paper's conv3d, 13^3
// for the 8^3 inputs of its backward-data). Interleaved, a texel is one point of four samples;
// otherwise four consecutive columns of (sample, point), so a row of the box costs whole
// texels.
void Conv::Impl::compact_columns(Pass& pass, const Layout& l, const Axes& lo, const Axes& box) const {
  if (box[0] <= 0 || box[1] <= 0 || box[2] <= 0) fail(spec.describe(), "a pass with no grid point stored (" + shapes() + ")");
  pass.groups.clear();
  const int64_t points_per_texel = l.interleave ? 1 : 4;
  for (int64_t group = 0; group < l.slots() / (l.interleave ? 4 : 1); ++group)
    for (int64_t z = lo[0]; z < lo[0] + box[0]; ++z)
      for (int64_t y = lo[1]; y < lo[1] + box[1]; ++y)
        for (int64_t x = lo[2]; x < lo[2] + box[2]; ++x) {
          const int32_t t = int32_t((group * l.g3() + (z * l.g[1] + y) * l.g[2] + x) / points_per_texel);
          if (pass.groups.empty() || pass.groups.back() != t) pass.groups.push_back(t);  // in increasing order
        }
  pass.N = 4 * int64_t(pass.groups.size());
}

// The stride phases of a backward-data pass, each a GEMM of the same size, become one dispatch
// (gl_WorkGroupID.z the phase, gemm_maps.glsl): one gather of every phase's A and one launch
// whose workgroups the device spreads over all phases, instead of a launch and a gather per
// phase of a few workgroups each (the decoder's transposed convolutions from 2^3 and 4^3 ran
// 2 to 12 workgroups a launch). Phases of different sizes stay separate passes.
void Conv::Impl::merge_phases(std::vector<Pass>& phases, Layout& b_layout) {
  bool same = phases.size() > 1;
  for (const Pass& q : phases) {
    const Pass& f = phases.front();
    same = same && q.M == f.M && q.K == f.K && q.lda == f.lda && (compact(q) || q.N == f.N);
  }
  if (!same) {
    for (Pass& q : phases) finish(q, b_layout);
    return;
  }
  Pass merged = phases.front();
  merged.phases = int64_t(phases.size());
  merged.a_index.clear(), merged.b_start.clear(), merged.groups.clear();
  for (const Pass& q : phases) merged.N = std::max(merged.N, q.N);  // compact phases padded to the longest
  for (Pass& q : phases) {
    merged.a_index.insert(merged.a_index.end(), q.a_index.begin(), q.a_index.end());
    to_read_units(q.b_start, b_layout);
    merged.b_start.insert(merged.b_start.end(), q.b_start.begin(), q.b_start.end());
    if (compact(q)) {
      q.groups.resize(size_t(merged.N / 4), -1);
      merged.b_start.insert(merged.b_start.end(), q.groups.begin(), q.groups.end());
    }
    for (int a = 0; a < 3; ++a) merged.b_start.push_back(q.push.add[a]);  // this phase's store map
  }
  merged.push.phase_table = int32_t(merged.b_start.size() / phases.size());
  finish(merged, b_layout);
  phases.assign(1, std::move(merged));
}

// Table offsets (in elements) in the unit the variant reads B in: texels of the shifted copy
// that starts them on a whole texel, or elements.
void Conv::Impl::to_read_units(std::vector<int32_t>& starts, const Layout& b_layout) const {
  if (texel())
    for (int32_t& o : starts) o = int32_t(o % 4 * (b_layout.len / 4) + o / 4);
}

// Row starts in the unit the variant reads B in, the tables uploaded, the GEMM sizes pushed.
void Conv::Impl::finish(Pass& pass, Layout& b_layout) {
  if (pass.phases == 1) {  // merge_phases() has converted and appended each phase's table
    to_read_units(pass.b_start, b_layout);
    pass.b_start.insert(pass.b_start.end(), pass.groups.begin(), pass.groups.end());  // in texels already
  }
  for (int64_t v : {pass.M, pass.N, pass.K, pass.lda, int64_t(b_layout.floats())})
    if (v > INT32_MAX / 2) fail(spec.describe(), "too large for 32-bit indexing (" + shapes() + ")");
  // (The weight pass has no table: its A is the output gradient. A scatter's planner sets its
  // A source itself: the weight, transposed.)
  const bool table = !pass.a_index.empty() && pass.phases == 1;  // merged phases always gather
  if (table) {
    bool same = pass.lda == pass.K, transposed = !texel() || pass.M % 4 == 0;  // texel: whole texels
    for (int64_t m = 0; m < pass.M && (same || transposed); ++m)
      for (int64_t k = 0; k < pass.lda; ++k) {
        const int32_t ix = pass.a_index[size_t(m * pass.lda + k)];
        same = same && ix == int32_t(m * pass.K + k);
        transposed = transposed && ix == (k < pass.K ? int32_t(k * pass.M + m) : -1);
      }
    pass.a_source = same ? Pass::ASource::Weight : transposed ? Pass::ASource::WeightTransposed : Pass::ASource::Gather;
  }
  if (pass.a_source == Pass::ASource::Gather && !pass.a_index.empty()) pass.a_index_t = int_tensor(ctx, pass.a_index);
  if (pass.k_list) {  // after the column starts: the list's length, then its texels
    pass.b_start.push_back(int32_t(pass.k_texels.size()));
    pass.b_start.insert(pass.b_start.end(), pass.k_texels.begin(), pass.k_texels.end());
  }
  pass.b_start_t = int_tensor(ctx, pass.b_start);
  pass.a_index.clear(), pass.b_start.clear(), pass.k_texels.clear(), pass.groups.clear();
  ConvPush& p = pass.push;
  p.M = int32_t(pass.M), p.N = int32_t(pass.N), p.K = int32_t(pass.K), p.ldb = 0;
  p.lda = int32_t(pass.a_source == Pass::ASource::WeightTransposed ? pass.M : pass.lda);
  p.ldc = int32_t(pass.N), p.alpha = 1.0f;
  p.k_chunk = int32_t(pass.split > 1 ? pass.k_chunk : round4(pass.K) + 64);  // one slice: past any K or list
  if (!pass.grid) p.ob = int32_t(pass.M * pass.N);  // between split-K slices
}

void Conv::Impl::regrid(Recorder& rec, const Layout& l, const Tensor& src, const Tensor& dst) const {
  AlignedArg s = aligned_arg(src, Access::Read), d = aligned_arg(dst, Access::Write);
  constexpr uint32_t kLocal = 256;
  if (l.channels_last) {  // a texel of four channels per invocation
    AlignedArg st = texel_arg(src, BindingKind::TexelScalar);
    if (d.offset % 4) fail(spec.describe(), "a channels-last layout must start on a vec4");
    RegridPush p{};
    p.len = int32_t(l.len), p.cs = int32_t(l.cs), p.channels = int32_t(l.channels), p.batch = p.samples = int32_t(l.batch);
    for (int a = 0; a < 3; ++a) p.s[a] = 1, p.g[a] = int32_t(l.g[a]), p.pad[a] = int32_t(l.pad[a]), p.extent[a] = int32_t(l.extent[a]);
    p.quads = int32_t(l.len / 4);
    p.div_cs = fast_divisor(uint32_t(l.cs / 4)), p.div_gx = fast_divisor(uint32_t(l.g[2]));
    p.div_gy = fast_divisor(uint32_t(l.g[1])), p.div_gz = fast_divisor(uint32_t(l.g[0]));
    p.src_off = int32_t(s.offset), p.dst_off = int32_t(d.offset), p.src_texel_off = int32_t(st.offset);
    auto grid = grid_1d(ctx, uint64_t(p.quads), kLocal);
    rec.dispatch(pipeline(ctx, "regrid", std::string("regrid_channels_last") + (st.whole ? "" : "_storage"),
                          {BindingKind::Storage, BindingKind::Storage, BindingKind::TexelScalar}, {kLocal, 0, 0, st.whole ? 1u : 0u, 0, 1}, sizeof p),
                 {s.arg, d.arg, st.arg}, p, grid.x, grid.y);
    return;
  }
  // At stride 1 or 2 along x, interleaved or with rows of whole texels, four grid points of a
  // row per invocation, the source read as RGBA32F texels (regrid.comp's QUADS); otherwise one
  // point or element, R32F.
  AlignedArg sq = texel_arg(src, BindingKind::Texel);
  const bool rows_of_texels = l.g[2] % 4 == 0 && l.cs % l.g[2] == 0 && l.len % 4 == 0;
  const bool quads = (l.interleave || rows_of_texels) && l.s[2] <= 2 && sq.whole && d.offset % 4 == 0;
  AlignedArg st = quads ? sq : texel_arg(src, BindingKind::TexelScalar);
  if (l.interleave && d.offset % 4) fail(spec.describe(), "an interleaved layout must start on a vec4");  // written as vec4s
  RegridPush p{};
  // Interleaved, the shader counts grid points of four samples: a channel holds cs / 4; with
  // quads, a row of gx points holds qx = ceil(gx / 4) quads.
  const int64_t qx = (l.g[2] + 3) / 4, gx = quads ? qx : l.g[2];
  const int64_t cs = l.interleave || quads ? l.cs / (l.interleave ? 4 : 1) / l.g[2] * gx : l.cs;
  p.len = int32_t(l.len), p.cs = int32_t(cs), p.channels = int32_t(l.channels);
  p.batch = int32_t(l.interleave ? l.slots() / 4 : l.batch), p.samples = int32_t(l.batch);
  for (int a = 0; a < 3; ++a)
    p.s[a] = int32_t(l.s[a]), p.g[a] = int32_t(l.g[a]), p.pad[a] = int32_t(l.pad[a]), p.extent[a] = int32_t(l.extent[a]);
  p.g[2] = int32_t(gx);
  p.row_points = int32_t(l.g[2]);
  // Interleaved, every row (the tail's included) of qx quads; otherwise every texel of the layout.
  p.quads = int32_t(l.interleave ? (l.len / 4 + l.g[2] - 1) / l.g[2] * qx : l.len / 4);
  p.div_cs = fast_divisor(uint32_t(cs)), p.div_gx = fast_divisor(uint32_t(gx));
  p.div_gy = fast_divisor(uint32_t(l.g[1])), p.div_gz = fast_divisor(uint32_t(l.g[0])), p.div_batch = fast_divisor(uint32_t(p.batch));
  p.src_off = int32_t(s.offset), p.dst_off = int32_t(d.offset), p.src_texel_off = int32_t(st.offset);
  // (With shifted copies, texels of the layout two at a time: regrid.comp's texel_quads().)
  const int64_t invocations = quads ? (l.shift4 && !l.interleave ? (p.quads + 1) / 2 : p.quads) : l.interleave ? l.len / 4 : l.len + (l.shift4 ? 3 : 0);
  auto grid = grid_1d(ctx, uint64_t(invocations), kLocal);
  const std::string name = std::string(l.shift4 ? "regrid_shift4" : l.interleave ? "regrid_interleave" : "regrid") +
                           (quads ? "_quads" : st.whole ? "" : "_storage");
  rec.dispatch(pipeline(ctx, "regrid", name, {BindingKind::Storage, BindingKind::Storage, quads ? BindingKind::Texel : BindingKind::TexelScalar},
                        {kLocal, l.shift4 ? 1u : 0u, l.interleave ? 1u : 0u, st.whole ? 1u : 0u, quads ? 1u : 0u}, sizeof p),
               {s.arg, d.arg, st.arg}, p, grid.x, grid.y);
}

// C (+)= A B of one pass, A gathered from w into scratch_w, or w itself when that is A and
// the variant can bind it where it is (texel reads need whole texels: an offset that is a
// multiple of 4 elements; otherwise it is copied).
void Conv::Impl::run(Recorder& rec, const Pass& pass, const Tensor& w, const Tensor& b_operand, const Tensor& c,
                     const Tensor& bias, float beta) const {
  const bool tx = texel();
  const BindingKind ab = tx ? BindingKind::Texel : BindingKind::Storage;
  const bool from_w = pass.a_source != Pass::ASource::Gather;
  const bool direct = from_w && (!tx || aligned_arg(w, Access::Read, ab).offset % 4 == 0);
  Tensor a = direct ? w.reshape({w.numel()}) : scratch_w.slice(0, from_w ? w.numel() : pass.phases * pass.M * pass.lda);
  if (from_w && !direct) copy(rec, w.reshape({w.numel()}), a);
  if (!from_w) {
    AlignedArg s = aligned_arg(w, Access::Read), d = aligned_arg(a, Access::Write);
    AlignedArg ix = aligned_arg(pass.a_index_t, Access::Read), st = texel_arg(w, BindingKind::TexelScalar);
    // The gather moves vec4s: its table (M x lda) and scratch_w are whole vec4s from 0.
    if (!vec4_fits(a.numel(), {ix, d})) fail(spec.describe(), "the weight gather's table is not in whole vec4s");
    struct {
      int32_t n, src_off, index_off, dst_off, src_texel_off;
    } p{int32_t(a.numel()) / 4, int32_t(s.offset), int32_t(ix.offset) / 4, int32_t(d.offset) / 4, int32_t(st.offset)};
    auto grid = grid_1d(ctx, uint64_t(p.n), 256);
    rec.dispatch(pipeline(ctx, "gather", st.whole ? "gather" : "gather_storage",
                          {BindingKind::Storage, BindingKind::Storage, BindingKind::Storage, BindingKind::TexelScalar}, {256, st.whole ? 1u : 0u}, sizeof p),
                 {s.arg, ix.arg, d.arg, st.arg}, p, grid.x, grid.y);
  }
  AlignedArg ga = aligned_arg(a, Access::Read, ab), gb = aligned_arg(b_operand, Access::Read, ab);
  const bool split = pass.split > 1;
  Tensor dst = split ? scratch_partial : c;
  AlignedArg gc = aligned_arg(dst, split ? Access::Write : Access::ReadWrite);
  AlignedArg gt = aligned_arg(pass.b_start_t, Access::Read);
  AlignedArg gbias = bias.defined() ? aligned_arg(bias, Access::Read) : gt;
  ConvPush p = pass.push;
  p.beta = split ? 0.0f : beta;
  p.a_off = int32_t(ga.offset), p.b_off = int32_t(gb.offset), p.c_off = int32_t(gc.offset), p.bias_off = int32_t(gbias.offset);
  const uint32_t grid_u = pass.grid ? 1 : 0, bias_u = bias.defined() ? 1 : 0;
  const uint32_t ta = pass.a_source == Pass::ASource::WeightTransposed ? 1 : 0;
  core(rec, "conv", pass, ta, grid_u, bias_u, {ga.arg, gb.arg, gc.arg, gt.arg, gbias.arg}, p);
  if (split) sum_rows(rec, scratch_partial, c, pass.split, beta);
}

// The implicit-GEMM dispatch of one pass, in the variant and block this device and its M, N
// take, over the push constants' M rows (a slice of the pass's); `stem` + "_texel" / "_tiled"
// names it in profiles.
void Conv::Impl::core(Recorder& rec, const std::string& stem, const Pass& pass, uint32_t ta, uint32_t grid, uint32_t bias,
                      std::initializer_list<Arg> args, const ConvPush& push) const {
  const uint32_t tb = pass.trans_b ? 1 : 0, il = pass.interleaved ? 1 : 0, phased = pass.phases > 1 ? 1 : 0, kl = pass.k_list ? 1 : 0;
  const std::vector<BindingKind> kinds{texel() ? BindingKind::Texel : BindingKind::Storage,
                                       texel() ? BindingKind::Texel : BindingKind::Storage, BindingKind::Storage,
                                       BindingKind::Storage, BindingKind::Storage};
  std::vector<uint32_t> spec;
  uint32_t rows, cols;
  if (texel()) {
    const TexelBlock t = block(pass);
    // C in whole vec4s (gemm_texel.glsl's C_VEC4): dense (the weight passes, a scatter's
    // columns) or a pointwise pass's grid.
    const uint32_t c_vec4 = (!grid || pass.vec4_groups) && push.N % 4 == 0 && push.c_off % 4 == 0 ? 1 : 0;
    // And dense C in pairs of vec4s where N and the offset are whole pairs (C_PAIRS), which
    // reorders a block's column groups: harmless to reaches(), which without LANES_K (the
    // weight pass's x taps) looks only at a column's place in its group.
    const uint32_t c_pairs = c_vec4 && !grid && !t.lanes_k && t.tg % 2 == 0 && push.N % 8 == 0 && push.c_off % 8 == 0 ? 1 : 0;
    spec = {t.wx, t.wy, ta, tb, t.tm, t.tg, 0, grid, bias, il, phased, kl, t.lanes_k ? 1u : 0u, c_vec4, compact(pass) ? 1u : 0u,
            pass.reach[0], pass.reach[1], pass.reach[2], pass.tap_steps, c_pairs, push.beta != 0.0f ? 1u : 0u,
            pass.a_dense ? 1u : 0u};
    rows = t.rows(), cols = t.columns();
  } else {
    spec = {kTiledLocal, kTiledLocal, ta, tb, kTiledBlock, kTiledBlock, kTiledK, grid, bias, il, phased}, rows = cols = kTiledBlock;
  }
  const std::string shader = texel() ? "conv_texel" : "conv_tiled";
  auto& pl = pipeline(ctx, shader, stem + (texel() ? "_texel" : "_tiled"), kinds, spec, sizeof push);
  rec.dispatch(pl, std::span<const Arg>(args.begin(), args.size()), &push, sizeof push,
               uint32_t((pass.N + cols - 1) / cols), uint32_t((push.M + rows - 1) / rows), uint32_t(std::max(pass.split, pass.phases)));
}

void Conv::Impl::lay_out_x(Recorder& rec, const Tensor& x) const {
  regrid(rec, x_layout, x, scratch_x);
  x_layout_of = x.range();
}

void Conv::Impl::eq_forward(Recorder& rec, const Tensor& x, const Tensor& w, const Tensor& bias, const Tensor& y) const {
  if (pointwise) {
    run(rec, fwd, w, direct_operand(rec, x, g.cin, g.cin * prod(g.out), scratch_x), y, bias, 0.0f);
    return;
  }
  if (xc_layout.channels_last) {
    regrid(rec, xc_layout, x, scratch_xc);
    x_layout_of = {};  // scratch_x does not hold x's layout: the weight pass lays it out itself
    run(rec, fwd, w, scratch_xc, y, bias, 0.0f);
    return;
  }
  lay_out_x(rec, x);
  run(rec, fwd, w, scratch_x, y, bias, 0.0f);
}

void Conv::Impl::eq_backward(Recorder& rec, const Tensor& gy, const Tensor& w, const Tensor& bias, const Tensor& gx) const {
  if (small_data(rec, gy, w, bias, gx)) return;
  if (bwd_zero_first) {
    if (bias.defined()) fail(spec.describe(), "a bias with phases no tap reaches is not supported");
    fill(rec, gx, 0.0f);
  }
  if (use_scatter) {
    // At batch 1 on a grid of whole texels the scatter's layout is gy itself.
    Tensor b = scratch_gy;
    if (g.batch == 1 && !scatter_layout.interleave && scatter_layout.g3() % 4 == 0)
      b = gy_as_is(rec, gy);
    else
      regrid(rec, scatter_layout, gy, scratch_gy);
    run(rec, scatter, w, b, scratch_cols, Tensor(), 0.0f);
    col2im(rec, gx, bias);
    return;
  }
  if (pointwise) return run(rec, bwd.front(), w, gy_as_is(rec, gy), gx, bias, 0.0f);
  regrid(rec, gy_phase_layout, gy, scratch_gy);
  for (const Pass& pass : bwd) run(rec, pass, w, scratch_gy, gx, bias, 0.0f);
}

// Weight and data passes by conv_small.comp where the grids are small enough for what an
// invocation reads of a channel and what it sums to sit in registers and every (output point,
// tap) pair to be unrolled: the texel variant, kernel, stride, padding and dilation below 16,
// taps and an input channel's points multiples of 8 and at most 64, a sample's output points
// a multiple of 4 and at most 16, and at most 1,024 pairs. The decoders' first transposed
// convolutions from 2^3 (seen from their output, 4^3 to 2^3: 64 taps x 8 points) take it.
void Conv::Impl::plan_small() {
  const Geometry& G = g;
  const int64_t taps = prod(G.k), points = prod(G.out), inputs = prod(G.in);
  if (!texel() || taps % 8 != 0 || taps > 64 || inputs % 8 != 0 || inputs > 64 || points % 4 != 0 || points > 16 ||
      points * taps > 1024)
    return;
  for (int a = 0; a < 3; ++a)
    if (G.k[a] > 15 || G.s[a] > 15 || G.p[a] > 15 || G.d[a] > 15) return;
  for (int a = 0; a < 3; ++a)
    small_axes[size_t(a)] = uint32_t(G.k[a] | G.s[a] << 4 | G.p[a] << 8 | G.d[a] << 12 | G.out[a] << 16 | G.in[a] << 24);
}

// conv_small.comp's WEIGHT rows an invocation, and invocations a workgroup along them.
constexpr uint32_t kSmallRows = 16, kSmallWy = 4;

void Conv::Impl::small_pass(Recorder& rec, uint32_t mode, const SmallArgs& a) const {
  const std::vector<BindingKind> kinds{BindingKind::Texel, BindingKind::Texel, BindingKind::Storage, BindingKind::Storage};
  const uint32_t lanes = ctx.profile().subgroup_size, wy = mode == 0 ? kSmallWy : 1;
  const std::vector<uint32_t> spec{lanes, wy, small_axes[0], small_axes[1], small_axes[2], mode, kSmallRows,
                                   g.batch == 1 ? 1u : 0u, a.reads_c ? 1u : 0u, a.bias ? 1u : 0u};
  auto& pl = pipeline(ctx, "conv_small", mode == 0 ? "conv_small_weight" : "conv_small_data", kinds, spec, sizeof a.push);
  const Arg args[] = {a.r.arg, a.gy.arg, a.c.arg, a.bias_arg.arg};
  const int64_t rows = mode == 0 ? (a.push[0] + int64_t(kSmallRows * wy) - 1) / int64_t(kSmallRows * wy) : g.batch;
  rec.dispatch(pl, args, a.push.data(), sizeof a.push, uint32_t((g.cin + lanes - 1) / lanes), uint32_t(rows));
}

int64_t Conv::Impl::gw_slice_rows() const {
  return std::max<int64_t>(1, int64_t(ctx.profile().max_storage_buffer_range / uint64_t(4 * wgt.N)));
}
Tensor Conv::Impl::gw_slice(const Tensor& gw, int64_t r0, int64_t rows) const {
  return gw.reshape({gw.numel()}).slice(r0 * wgt.N, (r0 + rows) * wgt.N);
}

bool Conv::Impl::small_weight(Recorder& rec, const Tensor& x, const Tensor& gy, const Tensor& gw, bool accumulate) const {
  if (small_axes[0] == 0) return false;
  SmallArgs a{texel_arg(x), texel_arg(gy)};
  if (!vec4_fits(0, {a.r, a.gy})) return false;
  const int64_t max_rows = gw_slice_rows();
  std::vector<AlignedArg> slices;
  for (int64_t r0 = 0; r0 < g.cout; r0 += max_rows) {
    slices.push_back(aligned_arg(gw_slice(gw, r0, std::min(max_rows, g.cout - r0)), Access::ReadWrite));
    if (slices.back().offset % 8 != 0) return false;
  }
  a.reads_c = accumulate;
  for (size_t i = 0; i < slices.size(); ++i) {
    const int64_t r0 = int64_t(i) * max_rows;
    a.c = a.bias_arg = slices[i];
    a.push = {int32_t(std::min(max_rows, g.cout - r0)), int32_t(g.cin), int32_t(g.batch), int32_t(g.cout), int32_t(r0),
              int32_t(a.r.offset), int32_t(a.gy.offset), int32_t(a.c.offset), 0};
    small_pass(rec, 0, a);
  }
  return true;
}

bool Conv::Impl::small_data(Recorder& rec, const Tensor& gy, const Tensor& w, const Tensor& bias, const Tensor& gx) const {
  if (small_axes[0] == 0) return false;
  SmallArgs a{texel_arg(w), texel_arg(gy), aligned_arg(gx, Access::Write)};
  if (!vec4_fits(0, {a.r, a.gy}) || a.c.offset % 8 != 0) return false;
  a.bias = bias.defined();
  a.bias_arg = a.bias ? aligned_arg(bias, Access::Read) : a.c;
  a.push = {int32_t(g.cout), int32_t(g.cin), int32_t(g.batch), int32_t(g.cout), 0,
            int32_t(a.r.offset), int32_t(a.gy.offset), int32_t(a.c.offset), int32_t(a.bias ? a.bias_arg.offset : 0)};
  small_pass(rec, 1, a);
  return true;
}

void Conv::Impl::eq_weight(Recorder& rec, const Tensor& x, const Tensor& gy, const Tensor& gw, bool accumulate, bool unchanged) const {
  if (small_weight(rec, x, gy, gw, accumulate)) return;
  // op(A) is gy on the grid, op(B)^T rows are x at each tap's offset: A is read directly,
  // not gathered, so bind it through a pass whose A is the dense layout. A pointwise pass reads
  // both where they lie.
  Tensor a_op, b_op = scratch_x;
  if (pointwise) {
    a_op = direct_operand(rec, gy, g.cout, pointwise_stride(), scratch_gy);
    b_op = direct_operand(rec, x, g.cin, pointwise_stride(), scratch_x);
  } else {
    const BufferRange r = x.range();
    if (!(unchanged && r.buffer == x_layout_of.buffer && r.offset == x_layout_of.offset && r.size == x_layout_of.size)) lay_out_x(rec, x);
    if (wgt.a_dense) {
      a_op = gy_as_is(rec, gy);
    } else {
      a_op = scratch_gy.slice(0, gy_dense_layout.floats());
      regrid(rec, gy_dense_layout, gy, a_op);
    }
  }
  const bool tx = texel();
  const BindingKind ab = tx ? BindingKind::Texel : BindingKind::Storage;
  AlignedArg ga = aligned_arg(a_op, Access::Read, ab), gb = aligned_arg(b_op, Access::Read, ab);
  const bool split = wgt.split > 1;
  AlignedArg gt = aligned_arg(wgt.b_start_t, Access::Read);
  // In slices of gw's rows (of gy's rows in A) where it is larger than a binding. (Split K
  // writes partial sums, not gw: it is not sliced.)
  const int64_t max_rows = split ? wgt.M : gw_slice_rows();
  for (int64_t r0 = 0; r0 < wgt.M; r0 += max_rows) {
    const int64_t rows = std::min(max_rows, wgt.M - r0);
    Tensor dst = split ? scratch_partial : gw_slice(gw, r0, rows);
    AlignedArg gc = aligned_arg(dst, split ? Access::Write : Access::ReadWrite);
    ConvPush p = wgt.push;
    p.M = int32_t(rows);
    p.beta = split ? 0.0f : (accumulate ? 1.0f : 0.0f);
    p.a_off = int32_t(ga.offset + r0 * wgt.lda), p.b_off = int32_t(gb.offset), p.c_off = int32_t(gc.offset), p.bias_off = 0;
    core(rec, "conv_weight", wgt, 0, 0, 0, {ga.arg, gb.arg, gc.arg, gt.arg, gt.arg}, p);
  }
  if (split) sum_rows(rec, scratch_partial, gw, wgt.split, accumulate ? 1.0f : 0.0f);
}

Conv::Conv(Context& ctx, const ConvSpec& spec, const Shape& input, int64_t out_channels, GemmVariant variant)
    : impl_(std::make_unique<Impl>(Impl{ctx, spec, input, {}, {}, variant, {}, {}, {}, {}, {}, {}, {}, false, {}, {}, {}, {}})) {
  Impl& I = *impl_;
  const std::string op = spec.transposed ? "conv_transpose" + std::to_string(spec.dims) + "d"
                                         : "conv" + std::to_string(spec.dims) + "d";
  if (spec.dims != 2 && spec.dims != 3) fail("conv", "dims must be 2 or 3, got " + std::to_string(spec.dims));
  if (int(input.size()) != spec.dims + 2)
    fail(op, "input must have " + std::to_string(spec.dims + 2) + " dimensions, got " + shape_string(input));
  for (int64_t v : input)
    if (v <= 0) fail(op, "zero-sized input " + shape_string(input));
  if (out_channels <= 0) fail(op, "out_channels must be positive, got " + std::to_string(out_channels));
  Axes in{1, 1, 1}, k, s, p, d, outp;
  for (int a = 0; a < 3; ++a) {
    const bool used = a >= 3 - spec.dims;
    k[a] = used ? spec.kernel[a] : 1, s[a] = used ? spec.stride[a] : 1, p[a] = used ? spec.padding[a] : 0;
    d[a] = used ? spec.dilation[a] : 1, outp[a] = used ? spec.output_padding[a] : 0;
    if (used) in[a] = input[size_t(2 + a - (3 - spec.dims))];
    if (k[a] < 1 || s[a] < 1 || d[a] < 1 || p[a] < 0 || outp[a] < 0)
      fail(op, "kernel, stride and dilation must be positive and padding non-negative (" + spec.describe() + ")");
    if (spec.transposed && outp[a] >= std::max(s[a], d[a]))
      fail(op, "output_padding must be smaller than stride or dilation (" + spec.describe() + ")");
    if (!spec.transposed && outp[a] != 0) fail(op, "output_padding is for transposed convolutions only");
  }
  if (variant == GemmVariant::Auto) I.variant = gemm_variant_for(ctx.profile());
  const int64_t batch = input[0], cin = input[1];
  Axes out;
  for (int a = 0; a < 3; ++a) {
    if (spec.transposed) {
      out[a] = (in[a] - 1) * s[a] - 2 * p[a] + d[a] * (k[a] - 1) + outp[a] + 1;
    } else {
      const int64_t span = in[a] + 2 * p[a] - d[a] * (k[a] - 1) - 1;
      out[a] = span < 0 ? 0 : span / s[a] + 1;
    }
    if (out[a] < 1)
      fail(op, "kernel larger than the padded input: " + spec.describe() + " on " + shape_string(input) + " gives no output");
  }
  I.out_shape = {batch, out_channels};
  for (int a = 3 - spec.dims; a < 3; ++a) I.out_shape.push_back(out[a]);
  I.w_shape = spec.transposed ? Shape{cin, out_channels} : Shape{out_channels, cin};
  for (int a = 3 - spec.dims; a < 3; ++a) I.w_shape.push_back(k[a]);
  if (spec.transposed)
    I.g = {batch, out_channels, cin, out, in, k, s, p, d};
  else
    I.g = {batch, cin, out_channels, in, out, k, s, p, d};
  I.plan();
}

Conv::~Conv() = default;
Conv::Conv(Conv&&) noexcept = default;
Conv& Conv::operator=(Conv&&) noexcept = default;

const ConvSpec& Conv::spec() const { return impl_->spec; }
const Shape& Conv::input_shape() const { return impl_->in_shape; }
const Shape& Conv::output_shape() const { return impl_->out_shape; }
const Shape& Conv::weight_shape() const { return impl_->w_shape; }
uint64_t Conv::largest_binding_bytes() const {
  const Impl& m = *impl_;
  uint64_t most = std::max({uint64_t(shape_numel(m.in_shape)), uint64_t(shape_numel(m.out_shape)), uint64_t(shape_numel(m.w_shape))}) * 4;
  for (const Tensor* t : {&m.scratch_x, &m.scratch_xc, &m.scratch_gy, &m.scratch_w, &m.scratch_partial, &m.scratch_cols})
    if (t->defined()) most = std::max(most, t->bytes());
  return most;
}
double Conv::flops() const {
  const Geometry& g = impl_->g;
  return 2.0 * double(g.batch) * double(g.cout) * double(prod(g.out)) * double(g.cin) * double(prod(g.k));
}

void Conv::forward(Recorder& rec, const Tensor& x, const Tensor& w, const Tensor& bias, const Tensor& y) const {
  const Impl& I = *impl_;
  I.check("forward", "input", x, I.in_shape);
  I.check("forward", "weight", w, I.w_shape);
  I.check("forward", "output", y, I.out_shape);
  if (bias.defined()) I.check("forward", "bias", bias, {I.out_shape[1]});
  if (I.spec.transposed)
    I.eq_backward(rec, x, w, bias, y);
  else
    I.eq_forward(rec, x, w, bias, y);
}

void Conv::backward_data(Recorder& rec, const Tensor& gy, const Tensor& w, const Tensor& gx) const {
  const Impl& I = *impl_;
  I.check("backward_data", "output gradient", gy, I.out_shape);
  I.check("backward_data", "weight", w, I.w_shape);
  I.check("backward_data", "input gradient", gx, I.in_shape);
  if (I.spec.transposed)
    I.eq_forward(rec, gy, w, Tensor(), gx);
  else
    I.eq_backward(rec, gy, w, Tensor(), gx);
}

void Conv::backward_weight(Recorder& rec, const Tensor& x, const Tensor& gy, const Tensor& gw, const Tensor& gbias,
                           bool accumulate, bool unchanged) const {
  const Impl& I = *impl_;
  I.check("backward_weight", "input", x, I.in_shape);
  I.check("backward_weight", "output gradient", gy, I.out_shape);
  I.check("backward_weight", "weight gradient", gw, I.w_shape);
  if (gbias.defined()) I.check("backward_weight", "bias gradient", gbias, {I.out_shape[1]});
  if (I.spec.transposed)
    I.eq_weight(rec, gy, x, gw, accumulate, unchanged);
  else
    I.eq_weight(rec, x, gy, gw, accumulate, unchanged);
  if (gbias.defined()) {
    int64_t spatial = 1;
    for (size_t a = 2; a < I.out_shape.size(); ++a) spatial *= I.out_shape[a];
    channel_sum(rec, gy.reshape({I.out_shape[0], I.out_shape[1], spatial}), gbias, accumulate ? 1.0f : 0.0f);
  }
}

}  // namespace nvs::kernels
