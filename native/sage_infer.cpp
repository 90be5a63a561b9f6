// The paper's estimator (3 x SAGEConv, mean aggregation, LeakyReLU, mean [+ sum] pool, linear
// head; learning/model.py) evaluated on many states of one environment (module antplan._gnn).
//
// The same mathematics as learning/fast.py::FastForward, state by state. For node i of a state,
// with in-neighbours N(i) (the static edges, then the state's dynamic edges whose target is a
// real node), layer k computes
//     a_i = (1 / max(1, |N(i)|)) sum_{j in N(i)} h_j              (edges in that order)
//     h'_i = LeakyReLU(b + W_2 a_i + W_1 h_i)                      (bias, then W_2, then W_1)
// and the readout is  y = c + w . [mean_i h_i (, sum_i h_i)]  (nodes in order). Every sum runs
// in the order written, one IEEE product and one addition per term (no fused multiply-add:
// -ffp-contract=off; no reassociation: no -ffast-math), so a state's output has the same bits
// in any batch and on any x86-64; the AVX2 clone of the kernel vectorises across output units
// only, which changes no rounding. The tests compare it with the PyG model (float32 rounding).
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/vector.h>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace nb = nanobind;
using namespace nb::literals;

namespace {

constexpr int kAbiVersion = 1;
using F32 = nb::ndarray<const float, nb::c_contig, nb::device::cpu>;
using I64 = nb::ndarray<const int64_t, nb::c_contig, nb::device::cpu>;

struct Layer {
  int in = 0, out = 0;
  std::vector<float> wt, bias;  // (2 in, out): W_2 transposed, then W_1 transposed; (out,) bias
};

//! A SAGE model's weights, ready for the kernel.
struct Model {
  std::vector<Layer> layers;
  std::vector<float> head;  // (H,) or (2H,)
  float head_bias = 0;
  bool add_pool = false;
  float slope = 0.01f;
};

std::vector<float> transposed(const F32& w, int rows, int cols) {
  std::vector<float> t(size_t(rows) * size_t(cols));
  const float* d = w.data();
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) t[size_t(c) * size_t(rows) + size_t(r)] = d[size_t(r) * cols + c];
  return t;
}

Model* make_model(std::vector<F32> w2, std::vector<F32> b, std::vector<F32> w1, F32 head,
                  float head_bias, bool add_pool, float slope) {
  if (w2.empty() || w2.size() != b.size() || w2.size() != w1.size())
    throw std::invalid_argument("sage model: one (W_2, b, W_1) triple per layer");
  auto m = std::make_unique<Model>();
  int width = -1;
  for (size_t k = 0; k < w2.size(); ++k) {
    if (w2[k].ndim() != 2 || w1[k].ndim() != 2 || b[k].ndim() != 1)
      throw std::invalid_argument("sage model: weights are matrices, biases vectors");
    Layer L;
    L.out = int(w2[k].shape(0));
    L.in = int(w2[k].shape(1));
    if (int(w1[k].shape(0)) != L.out || int(w1[k].shape(1)) != L.in || int(b[k].shape(0)) != L.out)
      throw std::invalid_argument("sage model: layer " + std::to_string(k) + " shapes differ");
    if (width >= 0 && L.in != width)
      throw std::invalid_argument("sage model: layer " + std::to_string(k) + " input width");
    width = L.out;
    L.wt = transposed(w2[k], L.out, L.in);
    const std::vector<float> w1t = transposed(w1[k], L.out, L.in);
    L.wt.insert(L.wt.end(), w1t.begin(), w1t.end());
    L.bias.assign(b[k].data(), b[k].data() + L.out);
    m->layers.push_back(std::move(L));
  }
  const size_t want = size_t(width) * (add_pool ? 2 : 1);
  if (head.ndim() != 1 || head.shape(0) != want)
    throw std::invalid_argument("sage model: head has " + std::to_string(head.shape(0)) +
                                " weights, expected " + std::to_string(want));
  m->head.assign(head.data(), head.data() + want);
  m->head_bias = head_bias;
  m->add_pool = add_pool;
  m->slope = slope;
  return m.release();
}

typedef float v8 __attribute__((vector_size(32)));

//! out (n, m) = bias + X (n, K) WT (K, m): every entry bias[o], then + X[i][k] WT[k][o] for k
//! in order. Four rows x eight outputs at a time stay in registers (vectorised across outputs
//! only, so the rounding is that of the scalar loop).
__attribute__((target_clones("avx2", "default"))) void gemm_bias(float* __restrict__ out,
                                                                  const float* __restrict__ X,
                                                                  int n, int K,
                                                                  const float* __restrict__ WT,
                                                                  int m,
                                                                  const float* __restrict__ bias) {
  int i = 0;
  for (; i + 4 <= n; i += 4) {
    const float *x0 = X + size_t(i) * K, *x1 = x0 + K, *x2 = x1 + K, *x3 = x2 + K;
    int o = 0;
    for (; o + 8 <= m; o += 8) {
      v8 b;
      __builtin_memcpy(&b, bias + o, sizeof b);
      v8 c0 = b, c1 = b, c2 = b, c3 = b;
      for (int k = 0; k < K; ++k) {
        v8 w;
        __builtin_memcpy(&w, WT + size_t(k) * m + o, sizeof w);
        c0 += x0[k] * w;
        c1 += x1[k] * w;
        c2 += x2[k] * w;
        c3 += x3[k] * w;
      }
      __builtin_memcpy(out + size_t(i) * m + o, &c0, sizeof c0);
      __builtin_memcpy(out + size_t(i + 1) * m + o, &c1, sizeof c1);
      __builtin_memcpy(out + size_t(i + 2) * m + o, &c2, sizeof c2);
      __builtin_memcpy(out + size_t(i + 3) * m + o, &c3, sizeof c3);
    }
    for (; o < m; ++o)
      for (int r = 0; r < 4; ++r) {
        float c = bias[o];
        for (int k = 0; k < K; ++k) c += X[size_t(i + r) * K + k] * WT[size_t(k) * m + o];
        out[size_t(i + r) * m + o] = c;
      }
  }
  for (; i < n; ++i)
    for (int o = 0; o < m; ++o) {
      float c = bias[o];
      for (int k = 0; k < K; ++k) c += X[size_t(i) * K + k] * WT[size_t(k) * m + o];
      out[size_t(i) * m + o] = c;
    }
}

struct Graph {
  int n;                              // real nodes
  std::vector<int64_t> start, src;    // static in-edges by target (CSR)
};

Graph static_graph(int n, const I64& src_a, const I64& dst_a) {
  Graph g{n, std::vector<int64_t>(size_t(n) + 1, 0), {}};
  const size_t E = src_a.shape(0);
  const int64_t *src = src_a.data(), *dst = dst_a.data();
  for (size_t e = 0; e < E; ++e) {
    if (dst[e] < 0 || dst[e] >= n || src[e] < 0 || src[e] >= n)
      throw std::invalid_argument("static edge out of range");
    ++g.start[size_t(dst[e]) + 1];
  }
  for (int i = 0; i < n; ++i) g.start[size_t(i) + 1] += g.start[size_t(i)];
  g.src.resize(E);
  std::vector<int64_t> fill(g.start.begin(), g.start.end() - 1);
  for (size_t e = 0; e < E; ++e) g.src[size_t(fill[size_t(dst[e])]++)] = src[e];  // edge order
  return g;
}

//! One state: x (n, F), its dynamic edges (src row, dst row of length ed); the model's output.
float forward_one(const Model& m, const Graph& g, const float* x, int f, const int64_t* dsrc,
                  const int64_t* ddst, int ed, std::vector<float>& h, std::vector<float>& nx,
                  std::vector<float>& agg, std::vector<float>& deg) {
  const int n = g.n;
  // in-degrees and dynamic in-neighbours of this state
  deg.assign(size_t(n), 0.f);
  for (int i = 0; i < n; ++i) deg[size_t(i)] = float(g.start[size_t(i) + 1] - g.start[size_t(i)]);
  for (int e = 0; e < ed; ++e)
    if (ddst[e] < n) {
      if (ddst[e] < 0 || dsrc[e] < 0 || dsrc[e] >= n)
        throw std::invalid_argument("dynamic edge out of range");
      deg[size_t(ddst[e])] += 1.f;
    }
  h.assign(x, x + size_t(n) * size_t(f));
  int width = f;
  for (const Layer& L : m.layers) {
    // agg row i = [mean of in-neighbours' h | h_i] (2 width)
    agg.assign(size_t(n) * 2 * size_t(width), 0.f);
    const size_t w2 = 2 * size_t(width);
    for (int i = 0; i < n; ++i) {
      float* a = &agg[size_t(i) * w2];
      for (int64_t q = g.start[size_t(i)]; q < g.start[size_t(i) + 1]; ++q) {
        const float* hs = &h[size_t(g.src[size_t(q)]) * width];
        for (int c = 0; c < width; ++c) a[c] += hs[c];
      }
    }
    for (int e = 0; e < ed; ++e)
      if (ddst[e] < n) {
        float* a = &agg[size_t(ddst[e]) * w2];
        const float* hs = &h[size_t(dsrc[e]) * width];
        for (int c = 0; c < width; ++c) a[c] += hs[c];
      }
    for (int i = 0; i < n; ++i) {
      float* a = &agg[size_t(i) * w2];
      const float inv = 1.f / std::max(1.f, deg[size_t(i)]);
      for (int c = 0; c < width; ++c) a[c] *= inv;
      std::copy(&h[size_t(i) * width], &h[size_t(i) * width] + width, a + width);
    }
    nx.resize(size_t(n) * size_t(L.out));
    gemm_bias(nx.data(), agg.data(), n, 2 * width, L.wt.data(), L.out, L.bias.data());
    for (float& v : nx) v = v >= 0.f ? v : v * m.slope;
    h.swap(nx);
    width = L.out;
  }
  float y = m.head_bias;
  float mean_dot = 0.f, sum_dot = 0.f;
  for (int c = 0; c < width; ++c) {
    float s = 0.f;
    for (int i = 0; i < n; ++i) s += h[size_t(i) * width + c];
    mean_dot += (s / float(n)) * m.head[size_t(c)];
    if (m.add_pool) sum_dot += s * m.head[size_t(width + c)];
  }
  y += mean_dot;
  if (m.add_pool) y += sum_dot;
  return y;
}

//! Outputs (B,) of x (B, N, F) float32 with static edges (src, dst) and dynamic edges
//! (B, 2, Ed) int64 (a slot whose target is >= N is unused).
nb::ndarray<nb::numpy, float, nb::ndim<1>> forward(const Model& m, F32 x, I64 src, I64 dst,
                                                   I64 dyn) {
  if (x.ndim() != 3 || dyn.ndim() != 3 || dyn.shape(1) != 2 || src.ndim() != 1 ||
      dst.ndim() != 1 || src.shape(0) != dst.shape(0))
    throw std::invalid_argument("forward: x (B, N, F), src/dst (E,), dynamic (B, 2, Ed)");
  const size_t B = x.shape(0), N = x.shape(1), F = x.shape(2), Ed = dyn.shape(2);
  if (dyn.shape(0) != B) throw std::invalid_argument("forward: one dynamic edge set per state");
  if (int(F) != m.layers[0].in)
    throw std::invalid_argument("forward: " + std::to_string(F) + " node features, the model " +
                                "reads " + std::to_string(m.layers[0].in));
  if (N == 0) throw std::invalid_argument("forward: graphs without nodes");
  const Graph g = static_graph(int(N), src, dst);
  auto* out = new std::vector<float>(B);
  std::unique_ptr<std::vector<float>> guard(out);
  {
    nb::gil_scoped_release release;
    std::vector<float> h, nx, agg, deg;
    const float* X = x.data();
    const int64_t* D = dyn.data();
    for (size_t b = 0; b < B; ++b)
      (*out)[b] = forward_one(m, g, X + b * N * F, int(F), D + b * 2 * Ed, D + b * 2 * Ed + Ed,
                              int(Ed), h, nx, agg, deg);
  }
  guard.release();
  nb::capsule owner(out, [](void* q) noexcept { delete static_cast<std::vector<float>*>(q); });
  return nb::ndarray<nb::numpy, float, nb::ndim<1>>(out->data(), {B}, owner);
}

}  // namespace

NB_MODULE(_gnn, m) {
  m.doc() = "The paper's SAGE estimator evaluated state by state in a fixed summation order.";
  m.def("abi_version", []() { return kAbiVersion; });
  nb::class_<Model>(m, "SageModel", "A SAGE model's weights (see native/sage_infer.cpp).")
      .def("__init__",
           [](Model* self, std::vector<F32> w2, std::vector<F32> b, std::vector<F32> w1,
              F32 head, float head_bias, bool add_pool, float slope) {
             std::unique_ptr<Model> tmp(make_model(w2, b, w1, head, head_bias, add_pool, slope));
             new (self) Model(std::move(*tmp));
           },
           "w2"_a, "b"_a, "w1"_a, "head"_a, "head_bias"_a, "add_pool"_a, "slope"_a)
      .def("forward", &forward, "x"_a, "src"_a, "dst"_a, "dynamic"_a,
           "Outputs (B,) float32 of states x (B, N, F) with static edges src/dst (E,) and\n"
           "dynamic edges (B, 2, Ed) int64 (targets >= N mark unused slots).");
}
