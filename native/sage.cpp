// The native SAGE training engine (see sage.hpp). Compiled with -ffp-contract=off and without
// -ffast-math: no fused multiply-add, no reassociation. The numeric kernels are written once
// (always inlined) and instantiated twice, for AVX2 and for the x86-64 baseline; each vector
// lane is one output element, so both paths compute the same operations in the same order.
#include "sage.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#if defined(__x86_64__) || defined(__i386__)
#define SAGE_AVX2 __attribute__((target("avx2")))
#define SAGE_HAVE_AVX2 1
#else
#define SAGE_HAVE_AVX2 0
#endif
#define SAGE_INLINE inline __attribute__((always_inline))

namespace antplan::sage {

namespace {

// A vector of W floats (W = 8: AVX2, W = 4: SSE2 or NEON), and unaligned loads and stores.
template <int W>
struct VecOf;
template <>
struct VecOf<4> {
  typedef float type __attribute__((vector_size(16)));
  typedef float unaligned __attribute__((vector_size(16), aligned(4), may_alias));
};
template <>
struct VecOf<8> {
  typedef float type __attribute__((vector_size(32)));
  typedef float unaligned __attribute__((vector_size(32), aligned(4), may_alias));
};
template <int W>
using Vec = typename VecOf<W>::type;

template <int W>
SAGE_INLINE Vec<W> load(const float* p) {
  return *reinterpret_cast<const typename VecOf<W>::unaligned*>(p);
}
template <int W>
SAGE_INLINE void store(float* p, Vec<W> v) {
  *reinterpret_cast<typename VecOf<W>::unaligned*>(p) = v;
}

// c[r, W v .. W v + W - 1] += sum over k = 0, 1, ... of a(r, k) * b[k, W v ..] for r < R,
// v < V, with a(r, k) = a[r * ars + k * aks]: the accumulators stay in registers over the k loop.
template <int W, int R, int V>
SAGE_INLINE void block(float* c, int64_t ldc, const float* a, int64_t ars, int64_t aks,
                       const float* b, int64_t ldb, int k_count) {
  Vec<W> acc[R][V];
  for (int r = 0; r < R; ++r)
    for (int v = 0; v < V; ++v) acc[r][v] = load<W>(c + r * ldc + W * v);
  for (int k = 0; k < k_count; ++k) {
    Vec<W> bv[V];
    for (int v = 0; v < V; ++v) bv[v] = load<W>(b + k * ldb + W * v);
    for (int r = 0; r < R; ++r) {
      const float s = a[r * ars + k * aks];
      for (int v = 0; v < V; ++v) acc[r][v] += s * bv[v];
    }
  }
  for (int r = 0; r < R; ++r)
    for (int v = 0; v < V; ++v) store<W>(c + r * ldc + W * v, acc[r][v]);
}

// Rows of C in blocks of R (then one by one), for V vectors of columns.
template <int W, int R, int V>
SAGE_INLINE void row_blocks(float* c, int64_t ldc, int rows, const float* a, int64_t ars,
                            int64_t aks, const float* b, int64_t ldb, int k_count) {
  int r = 0;
  for (; r + R <= rows; r += R)
    block<W, R, V>(c + r * ldc, ldc, a + r * ars, ars, aks, b, ldb, k_count);
  for (; r < rows; ++r) block<W, 1, V>(c + r * ldc, ldc, a + r * ars, ars, aks, b, ldb, k_count);
}

// C (rows x cols, cols a multiple of kLane) += A (rows x k_count) B (k_count x cols); every
// element of C sums its k_count products in the order k = 0, 1, ..., whatever W and the
// blocking are. Blocks of R x V vectors keep 12 accumulators (of 16 vector registers) busy.
template <int W>
SAGE_INLINE void gemm(float* c, int64_t ldc, int rows, int cols, const float* a, int64_t ars,
                      int64_t aks, const float* b, int64_t ldb, int k_count) {
  for (int j = 0; j < cols; j += 4 * W) {
    float* cj = c + j;
    switch (std::min(4, (cols - j) / W)) {
      case 1: row_blocks<W, 8, 1>(cj, ldc, rows, a, ars, aks, b + j, ldb, k_count); break;
      case 2: row_blocks<W, 6, 2>(cj, ldc, rows, a, ars, aks, b + j, ldb, k_count); break;
      case 3: row_blocks<W, 4, 3>(cj, ldc, rows, a, ars, aks, b + j, ldb, k_count); break;
      default: row_blocks<W, 3, 4>(cj, ldc, rows, a, ars, aks, b + j, ldb, k_count); break;
    }
  }
}

// out = z > 0 ? d : d * slope, branch-free: LeakyReLU (d = z) and its backward (d = dL/dout;
// torch's: the slope where z <= 0).
template <int W>
SAGE_INLINE void leaky(const float* z, const float* d, float* out, int64_t count, float slope) {
  for (int64_t i = 0; i < count; i += W) {
    const Vec<W> zi = load<W>(z + i), di = load<W>(d + i);
    store<W>(out + i, zi > 0.0f ? di : di * slope);
  }
}

template <int W>
SAGE_INLINE void add_row(float* dst, const float* src, int width) {
  for (int k = 0; k < width; k += W) store<W>(dst + k, load<W>(dst + k) + load<W>(src + k));
}

template <int W>
SAGE_INLINE void divide_rows(float* m, int rows, int width, const float* by) {
  for (int i = 0; i < rows; ++i) {
    float* row = m + int64_t(i) * width;
    for (int k = 0; k < width; k += W) store<W>(row + k, load<W>(row + k) / by[i]);
  }
}

// Mean over each node's in-neighbours of h (width w) into a: sums in edge order, then / degree.
template <int W>
SAGE_INLINE void neighbour_mean(const Batch& bt, const float* h, float* a, int w) {
  std::memset(a, 0, sizeof(float) * size_t(bt.n_nodes) * size_t(w));
  const size_t n_edges = bt.esrc.size();
  for (size_t e = 0; e < n_edges; ++e)
    add_row<W>(a + int64_t(bt.edst[e]) * w, h + int64_t(bt.esrc[e]) * w, w);
  divide_rows<W>(a, bt.n_nodes, w, bt.degree.data());
}

template <int W>
SAGE_INLINE void forward_impl(const Net& net, Batch& bt, float* pred) {
  const int n = bt.n_nodes, L = int(net.layer_.size());
  const float slope = net.shape().slope;
  for (int l = 0; l < L; ++l) {
    const Net::Layer& ly = net.layer_[l];
    const float* h = bt.h[l].data();
    float* a = bt.a[l].data();
    float* z = bt.z[l].data();
    neighbour_mean<W>(bt, h, a, ly.pci);
    for (int i = 0; i < n; ++i) std::memcpy(z + i * ly.pco, ly.b.data(), sizeof(float) * ly.pco);
    gemm<W>(z, ly.pco, n, ly.pco, a, ly.pci, 1, ly.wl_t.data(), ly.pco, ly.ci);
    gemm<W>(z, ly.pco, n, ly.pco, h, ly.pci, 1, ly.wr_t.data(), ly.pco, ly.ci);
    float* out = bt.h[l + 1].data();
    leaky<W>(z, z, out, int64_t(n) * ly.pco, slope);
  }
  const Net::Layer& last = net.layer_[L - 1];
  const int width = last.co, hw = net.shape().mean_add ? 2 * width : width;
  const float* h = bt.h[L].data();
  const float* head_w = net.params().data() + net.off_head_w_;
  const float head_b = net.params()[net.off_head_b_];
  for (int g = 0; g < bt.n_graphs; ++g) {
    float* p = bt.pooled.data() + g * hw;
    std::fill(p, p + hw, 0.0f);
    for (int i = bt.graph_start[g]; i < bt.graph_start[g + 1]; ++i)
      for (int k = 0; k < width; ++k) p[k] += h[i * last.pco + k];
    const float count = float(std::max(bt.graph_start[g + 1] - bt.graph_start[g], 1));
    for (int k = 0; k < width; ++k) {
      if (hw > width) p[width + k] = p[k];
      p[k] = p[k] / count;
    }
    float s = 0.0f;
    for (int k = 0; k < hw; ++k) s += p[k] * head_w[k];
    pred[g] = s + head_b;
  }
}

// dL/d(last layer's node states) from dL/dpred, through the head and the pooling.
SAGE_INLINE void head_backward(Net& net, Batch& bt, const float* dpred, float* grad) {
  const Net::Layer& last = net.layer_.back();
  const int width = last.co, hw = net.shape().mean_add ? 2 * width : width;
  const float* head_w = net.params().data() + net.off_head_w_;
  float* gw = grad + net.off_head_w_;
  float gb = 0.0f;
  std::fill(gw, gw + hw, 0.0f);
  for (int g = 0; g < bt.n_graphs; ++g) {
    gb += dpred[g];
    for (int k = 0; k < hw; ++k) gw[k] += dpred[g] * bt.pooled[g * hw + k];
  }
  grad[net.off_head_b_] = gb;
  float* dh = bt.dh.data();
  std::memset(dh, 0, sizeof(float) * size_t(bt.n_nodes) * size_t(last.pco));
  for (int g = 0; g < bt.n_graphs; ++g) {
    const float count = float(std::max(bt.graph_start[g + 1] - bt.graph_start[g], 1));
    for (int i = bt.graph_start[g]; i < bt.graph_start[g + 1]; ++i)
      for (int k = 0; k < width; ++k) {
        float d = dpred[g] * head_w[k] / count;
        if (hw > width) d += dpred[g] * head_w[width + k];
        dh[i * last.pco + k] = d;
      }
  }
}

// One layer backwards: its weight gradients from dL/dh' (bt.dh), and, unless it is the first
// layer, dL/dh of its input into bt.dh.
template <int W>
SAGE_INLINE void layer_backward(Net& net, Batch& bt, int l, float slope) {
  Net::Layer& ly = net.layer_[l];
  const int n = bt.n_nodes;
  const float* z = bt.z[l].data();
  float* dz = bt.dz.data();
  float* dh = bt.dh.data();
  leaky<W>(z, dh, dz, int64_t(n) * ly.pco, slope);
  std::fill(ly.gb.begin(), ly.gb.end(), 0.0f);
  for (int i = 0; i < n; ++i) add_row<W>(ly.gb.data(), dz + i * ly.pco, ly.pco);
  std::fill(ly.gwl.begin(), ly.gwl.end(), 0.0f);
  std::fill(ly.gwr.begin(), ly.gwr.end(), 0.0f);
  gemm<W>(ly.gwl.data(), ly.pci, ly.co, ly.pci, dz, 1, ly.pco, bt.a[l].data(), ly.pci, n);
  gemm<W>(ly.gwr.data(), ly.pci, ly.co, ly.pci, dz, 1, ly.pco, bt.h[l].data(), ly.pci, n);
  if (l == 0) return;
  float* da = bt.da.data();
  std::memset(dh, 0, sizeof(float) * size_t(n) * size_t(ly.pci));
  std::memset(da, 0, sizeof(float) * size_t(n) * size_t(ly.pci));
  gemm<W>(dh, ly.pci, n, ly.pci, dz, ly.pco, 1, ly.wr_n.data(), ly.pci, ly.co);
  gemm<W>(da, ly.pci, n, ly.pci, dz, ly.pco, 1, ly.wl_n.data(), ly.pci, ly.co);
  divide_rows<W>(da, n, ly.pci, bt.degree.data());
  const size_t n_edges = bt.esrc.size();
  for (size_t e = 0; e < n_edges; ++e)
    add_row<W>(dh + int64_t(bt.esrc[e]) * ly.pci, da + int64_t(bt.edst[e]) * ly.pci, ly.pci);
}

template <int W>
SAGE_INLINE void backward_impl(Net& net, Batch& bt, const float* dpred, float* grad) {
  head_backward(net, bt, dpred, grad);
  const float slope = net.shape().slope;
  for (int l = int(net.layer_.size()) - 1; l >= 0; --l) {
    layer_backward<W>(net, bt, l, slope);
    const Net::Layer& ly = net.layer_[l];
    for (int j = 0; j < ly.co; ++j) {
      std::memcpy(grad + ly.off_wl + j * ly.ci, ly.gwl.data() + j * ly.pci, sizeof(float) * ly.ci);
      std::memcpy(grad + ly.off_wr + j * ly.ci, ly.gwr.data() + j * ly.pci, sizeof(float) * ly.ci);
    }
    std::memcpy(grad + ly.off_b, ly.gb.data(), sizeof(float) * ly.co);
  }
}

struct AdamScalars {
  float c1, one_minus_c1, b2, c2, bc2_sqrt, eps, step_size;
  bool small_weight;
};

// Adam (Kingma & Ba; torch.optim.Adam without weight decay, amsgrad or maximize), elementwise:
// m += (1 - beta1) (g - m) (a lerp), v = beta2 v + (1 - beta2) g^2,
// p -= (lr / (1 - beta1^t)) m / (sqrt(v) / sqrt(1 - beta2^t) + eps).
SAGE_INLINE void adam_impl(float* p, const float* g, float* m, float* v, int64_t count,
                           const AdamScalars& s) {
  for (int64_t i = 0; i < count; ++i) {
    const float gi = g[i];
    m[i] = s.small_weight ? m[i] + s.c1 * (gi - m[i]) : gi - (gi - m[i]) * s.one_minus_c1;
    v[i] = v[i] * s.b2 + s.c2 * gi * gi;
    const float denom = std::sqrt(v[i]) / s.bc2_sqrt + s.eps;
    p[i] = p[i] - s.step_size * m[i] / denom;
  }
}

void forward_base(const Net& net, Batch& bt, float* pred) { forward_impl<4>(net, bt, pred); }
void backward_base(Net& net, Batch& bt, const float* dpred, float* grad) {
  backward_impl<4>(net, bt, dpred, grad);
}
void adam_base(float* p, const float* g, float* m, float* v, int64_t n, const AdamScalars& s) {
  adam_impl(p, g, m, v, n, s);
}
#if SAGE_HAVE_AVX2
SAGE_AVX2 void forward_avx2(const Net& net, Batch& bt, float* pred) {
  forward_impl<8>(net, bt, pred);
}
SAGE_AVX2 void backward_avx2(Net& net, Batch& bt, const float* dpred, float* grad) {
  backward_impl<8>(net, bt, dpred, grad);
}
SAGE_AVX2 void adam_avx2(float* p, const float* g, float* m, float* v, int64_t n,
                         const AdamScalars& s) {
  adam_impl(p, g, m, v, n, s);
}
#endif

}  // namespace

std::string Graphs::check() const {
  if (features < 1) return "node features must have at least one column";
  if (node_ptr.empty() || edge_ptr.size() != node_ptr.size())
    return "node_ptr and edge_ptr must have the same length, at least 1";
  if (node_ptr[0] != 0 || edge_ptr[0] != 0) return "node_ptr and edge_ptr must start at 0";
  if (int64_t(x.size()) != node_ptr.back() * features)
    return "x must have node_ptr[-1] rows";
  if (int64_t(src.size()) != edge_ptr.back() || dst.size() != src.size())
    return "edge_index must have edge_ptr[-1] columns";
  for (int64_t g = 0; g < size(); ++g) {
    const int64_t n = node_ptr[g + 1] - node_ptr[g];
    if (n < 0 || edge_ptr[g + 1] < edge_ptr[g]) return "node_ptr and edge_ptr must not decrease";
    if (n > (1 << 20)) return "graph " + std::to_string(g) + " has more than 2^20 nodes";
    for (int64_t e = edge_ptr[g]; e < edge_ptr[g + 1]; ++e)
      if (src[e] < 0 || src[e] >= n || dst[e] < 0 || dst[e] >= n)
        return "graph " + std::to_string(g) + ": edge " + std::to_string(e - edge_ptr[g]) +
               " names a node outside the graph";
  }
  return "";
}

Net::Net(Shape shape, AdamConfig adam, bool use_avx2)
    : shape_(std::move(shape)), adam_(adam), avx2_(use_avx2 && SAGE_HAVE_AVX2) {
  if (shape_.widths.size() < 2) throw std::invalid_argument("widths: need input and >= 1 layer");
  for (int w : shape_.widths)
    if (w < 1 || w > 4096) throw std::invalid_argument("widths must be in [1, 4096]");
  layers_ = int(shape_.widths.size()) - 1;
  int64_t off = 0;
  layer_.resize(size_t(layers_));
  for (int l = 0; l < layers_; ++l) {
    Layer& ly = layer_[l];
    ly.ci = shape_.widths[l];
    ly.co = shape_.widths[l + 1];
    ly.pci = padded(ly.ci);
    ly.pco = padded(ly.co);
    ly.off_wl = off;
    ly.off_b = off + int64_t(ly.co) * ly.ci;
    ly.off_wr = ly.off_b + ly.co;
    off = ly.off_wr + int64_t(ly.co) * ly.ci;
    ly.wl_t.assign(size_t(ly.ci) * ly.pco, 0.0f);
    ly.wr_t.assign(size_t(ly.ci) * ly.pco, 0.0f);
    ly.b.assign(size_t(ly.pco), 0.0f);
    ly.wl_n.assign(size_t(ly.co) * ly.pci, 0.0f);
    ly.wr_n.assign(size_t(ly.co) * ly.pci, 0.0f);
    ly.gwl.assign(size_t(ly.co) * ly.pci, 0.0f);
    ly.gwr.assign(size_t(ly.co) * ly.pci, 0.0f);
    ly.gb.assign(size_t(ly.pco), 0.0f);
  }
  head_width_ = shape_.widths.back() * (shape_.mean_add ? 2 : 1);
  off_head_w_ = off;
  off_head_b_ = off + head_width_;
  params_.assign(size_t(off_head_b_ + 1), 0.0f);
  grad_.assign(params_.size(), 0.0f);
  m_.assign(params_.size(), 0.0f);
  v_.assign(params_.size(), 0.0f);
  batch_.h.resize(size_t(layers_) + 1);
  batch_.a.resize(size_t(layers_));
  batch_.z.resize(size_t(layers_));
}

void Net::set_params(const float* p) {
  std::memcpy(params_.data(), p, sizeof(float) * params_.size());
  refresh_weights();
}

void Net::set_step_count(int64_t t) {
  if (t < 0) throw std::invalid_argument("step count must be >= 0");
  t_ = t;
  beta1_t_ = beta2_t_ = 1.0;
  for (int64_t i = 0; i < t; ++i) {
    beta1_t_ *= adam_.beta1;
    beta2_t_ *= adam_.beta2;
  }
}

// The padded copies of the weights the kernels read, from params_.
void Net::refresh_weights() {
  for (Layer& ly : layer_) {
    const float* wl = params_.data() + ly.off_wl;
    const float* wr = params_.data() + ly.off_wr;
    for (int j = 0; j < ly.co; ++j)
      for (int k = 0; k < ly.ci; ++k) {
        ly.wl_t[size_t(k) * ly.pco + j] = ly.wl_n[size_t(j) * ly.pci + k] = wl[j * ly.ci + k];
        ly.wr_t[size_t(k) * ly.pco + j] = ly.wr_n[size_t(j) * ly.pci + k] = wr[j * ly.ci + k];
      }
    std::memcpy(ly.b.data(), params_.data() + ly.off_b, sizeof(float) * ly.co);
  }
}

// The batch of graphs ids[0..n): node rows (padded), edges with batch node indices, degrees.
void Net::gather(const Graphs& g, const int64_t* ids, int n) {
  Batch& bt = batch_;
  bt.n_graphs = n;
  bt.graph_start.assign(size_t(n) + 1, 0);
  bt.esrc.clear();
  bt.edst.clear();
  for (int b = 0; b < n; ++b) {
    const int64_t id = ids[b];
    const int32_t base = bt.graph_start[b];
    for (int64_t e = g.edge_ptr[id]; e < g.edge_ptr[id + 1]; ++e) {
      bt.esrc.push_back(base + g.src[e]);
      bt.edst.push_back(base + g.dst[e]);
    }
    bt.graph_start[b + 1] = base + int32_t(g.node_ptr[id + 1] - g.node_ptr[id]);
  }
  const int nodes = bt.graph_start[n];
  bt.n_nodes = nodes;
  bt.degree.assign(size_t(nodes), 0.0f);
  for (int32_t d : bt.edst) bt.degree[d] += 1.0f;
  for (float& d : bt.degree) d = std::max(d, 1.0f);
  int widest = 0;
  for (const Layer& ly : layer_) widest = std::max({widest, ly.pci, ly.pco});
  if (int64_t(nodes) * widest > INT32_MAX)
    throw std::invalid_argument("batch too large: " + std::to_string(nodes) + " nodes");
  for (int l = 0; l < layers_; ++l) {
    const Layer& ly = layer_[l];
    bt.h[l].resize(size_t(nodes) * ly.pci);
    bt.a[l].resize(size_t(nodes) * ly.pci);
    bt.z[l].resize(size_t(nodes) * ly.pco);
  }
  bt.h[layers_].resize(size_t(nodes) * layer_.back().pco);
  bt.pooled.resize(size_t(n) * head_width_);
  for (auto* s : {&bt.dz, &bt.dh, &bt.da}) s->resize(size_t(nodes) * widest);
  const int f = g.features, pf = layer_[0].pci;
  float* h0 = bt.h[0].data();
  std::memset(h0, 0, sizeof(float) * size_t(nodes) * pf);
  for (int b = 0; b < n; ++b) {
    const float* x = g.x.data() + g.node_ptr[ids[b]] * f;
    for (int i = bt.graph_start[b]; i < bt.graph_start[b + 1]; ++i, x += f)
      std::memcpy(h0 + size_t(i) * pf, x, sizeof(float) * f);
  }
}

void Net::forward(const Graphs& g, const int64_t* ids, int n, float* pred) {
  gather(g, ids, n);
#if SAGE_HAVE_AVX2
  if (avx2_) return forward_avx2(*this, batch_, pred);
#endif
  forward_base(*this, batch_, pred);
}

void Net::backward(const float* dpred) {
#if SAGE_HAVE_AVX2
  if (avx2_) return backward_avx2(*this, batch_, dpred, grad_.data());
#endif
  backward_base(*this, batch_, dpred, grad_.data());
}

void Net::adam_step() {
  ++t_;
  beta1_t_ *= adam_.beta1;
  beta2_t_ *= adam_.beta2;
  const double c1 = 1.0 - adam_.beta1;
  AdamScalars s{};
  s.c1 = float(c1);
  s.one_minus_c1 = 1.0f - float(c1);
  s.small_weight = std::abs(float(c1)) < 0.5f;
  s.b2 = float(adam_.beta2);
  s.c2 = float(1.0 - adam_.beta2);
  s.bc2_sqrt = float(std::sqrt(1.0 - beta2_t_));
  s.eps = float(adam_.eps);
  s.step_size = float(adam_.lr / (1.0 - beta1_t_));
  const int64_t n = n_params();
#if SAGE_HAVE_AVX2
  if (avx2_) {
    adam_avx2(params_.data(), grad_.data(), m_.data(), v_.data(), n, s);
    return refresh_weights();
  }
#endif
  adam_base(params_.data(), grad_.data(), m_.data(), v_.data(), n, s);
  refresh_weights();
}

void Net::predict(const Graphs& g, const int64_t* ids, int64_t n, float* out, int chunk) {
  for (int64_t i = 0; i < n; i += chunk)
    forward(g, ids + i, int(std::min<int64_t>(chunk, n - i)), out + i);
}

StepsResult Net::train_mae(const Graphs& g, const int64_t* order, int64_t n, const float* y,
                           int batch, int64_t k0, int64_t k1) {
  StepsResult r;
  const size_t cap = size_t(batch);
  std::vector<float> pred(cap), target(cap), dpred(cap);
  for (int64_t k = k0; k < k1; ++k) {
    const int64_t start = k * batch;
    const int count = int(std::min<int64_t>(batch, n - start));
    forward(g, order + start, count, pred.data());
    for (int i = 0; i < count; ++i) target[i] = y[order[start + i]];
    const float loss = mae(pred.data(), target.data(), count, dpred.data());
    if (!std::isfinite(loss)) {
      r.failed_step = k;
      r.failed_loss = loss;
      return r;
    }
    backward(dpred.data());
    adam_step();
    r.abs_sum += double(loss * float(count));
  }
  return r;
}

float mae(const float* pred, const float* y, int n, float* dpred) {
  const float w = 1.0f / float(n);
  float sum = 0.0f;
  for (int i = 0; i < n; ++i) {
    const float d = pred[i] - y[i];
    sum += std::fabs(d);
    dpred[i] = d > 0.0f ? w : (d < 0.0f ? -w : 0.0f);
  }
  return sum / float(n);
}

}  // namespace antplan::sage
