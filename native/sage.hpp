// The native training engine of the paper's SAGE model (antplan.learning.engine): forward pass,
// MAE loss, hand-written backward pass and Adam over batches of small graphs, in float32.
//
// The model is the one of antplan.learning.model (arch "sage"): L layers
//   z_i = W_l (1/deg_i sum_{j -> i} h_j) + b + W_r h_i,   h_i' = LeakyReLU(z_i)
// (deg_i = in-degree, clamped to 1), then per graph the mean of the last layer's node states
// (and their sum, for pool "mean+add") and a linear head. The loss is a separate piece: forward()
// returns the batch's predictions, backward() takes dL/dpred, so another loss only has to supply
// its gradient (mae() is the paper's).
//
// Determinism: every sum has a fixed order (GEMMs accumulate over k in ascending order, one
// output element per vector lane; neighbour sums in edge order; pooling in node order), the
// file is compiled with -ffp-contract=off and without -ffast-math, and the AVX2 and the
// baseline (SSE2) code paths run the same IEEE operations lane by lane, so both give the same
// bits on every x86-64 machine. Results do not depend on how graphs are grouped into batches
// for predict().
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace antplan::sage {

//! Every padded row holds a multiple of this many floats (one 256-bit vector).
constexpr int kLane = 8;
inline int padded(int w) { return (w + kLane - 1) / kLane * kLane; }

//! A set of graphs: graph g has nodes node_ptr[g]..node_ptr[g+1]-1 of x and edges
//! edge_ptr[g]..edge_ptr[g+1]-1 (src -> dst, node indices local to the graph).
struct Graphs {
  int features = 0;
  std::vector<float> x;  // (total nodes, features)
  std::vector<int32_t> src, dst;
  std::vector<int64_t> node_ptr, edge_ptr;
  int64_t size() const { return int64_t(node_ptr.size()) - 1; }
  //! Empty string if consistent, else what is wrong.
  std::string check() const;
};

struct Shape {
  std::vector<int> widths;  // input features, then the width of every layer
  bool mean_add = false;    // readout [mean, sum] instead of the mean
  float slope = 0.01f;      // LeakyReLU negative slope
};

struct AdamConfig {
  double lr = 0.01, beta1 = 0.9, beta2 = 0.999, eps = 1e-8;
};

//! Outcome of train_mae: the summed |error| of the steps run, or the first non-finite loss.
struct StepsResult {
  double abs_sum = 0.0;
  int64_t failed_step = -1;  // -1: all steps ran
  float failed_loss = 0.0f;
};

//! One batch's activations, kept from forward() for backward().
struct Batch {
  int n_graphs = 0, n_nodes = 0;
  std::vector<int32_t> graph_start;  // (n_graphs + 1) first node of each graph
  std::vector<int32_t> esrc, edst;   // the batch's edges, batch node indices
  std::vector<float> degree;         // (n_nodes) in-degree clamped to 1
  std::vector<std::vector<float>> h, a, z;  // per layer: input, neighbour mean, pre-activation
  std::vector<float> pooled;                // (n_graphs, head width)
  std::vector<float> dz, dh, da;            // backward scratch
};

class Net {
 public:
  Net(Shape shape, AdamConfig adam, bool use_avx2);

  int64_t n_params() const { return int64_t(params_.size()); }
  const Shape& shape() const { return shape_; }
  bool avx2() const { return avx2_; }
  //! Parameters in torch's order (per layer lin_l.weight, lin_l.bias, lin_r.weight; then
  //! head.weight, head.bias), each row-major as torch stores it.
  const std::vector<float>& params() const { return params_; }
  void set_params(const float* p);
  const std::vector<float>& grad() const { return grad_; }
  //! Replace grad() (e.g. by another implementation's, to check adam_step alone).
  void set_grad(const float* g) { grad_.assign(g, g + grad_.size()); }
  //! Adam's state: first and second moments (same layout as params) and the step count.
  std::vector<float>& exp_avg() { return m_; }
  std::vector<float>& exp_avg_sq() { return v_; }
  int64_t step_count() const { return t_; }
  void set_step_count(int64_t t);

  //! Predictions of graphs ids[0..n) (n >= 1), activations kept for backward().
  void forward(const Graphs& g, const int64_t* ids, int n, float* pred);
  //! Gradients (grad()) of the loss whose derivative by the last forward's predictions is dpred.
  void backward(const float* dpred);
  //! One Adam update of params() with grad().
  void adam_step();
  //! Predictions of graphs ids[0..n), chunk graphs per pass.
  void predict(const Graphs& g, const int64_t* ids, int64_t n, float* out, int chunk = 64);
  //! Steps k0..k1-1 of an epoch: step k trains on graphs order[k*batch .. (k+1)*batch) (the
  //! last one shorter) with the MAE against y (indexed by graph), then Adam.
  StepsResult train_mae(const Graphs& g, const int64_t* order, int64_t n, const float* y,
                        int batch, int64_t k0, int64_t k1);

 private:
  void gather(const Graphs& g, const int64_t* ids, int n);
  void refresh_weights();

  Shape shape_;
  AdamConfig adam_;
  bool avx2_;
  int layers_ = 0, head_width_ = 0;
  std::vector<float> params_, grad_, m_, v_;
  int64_t t_ = 0;
  double beta1_t_ = 1.0, beta2_t_ = 1.0;  // beta^t by repeated multiplication (no pow)

 public:  // read by the kernels in sage.cpp
  struct Layer {
    int ci = 0, co = 0, pci = 0, pco = 0;
    int64_t off_wl = 0, off_b = 0, off_wr = 0;  // offsets into params_
    std::vector<float> wl_t, wr_t, b;           // (ci, pco), (ci, pco), (pco): forward
    std::vector<float> wl_n, wr_n;              // (co, pci) x 2: backward
    std::vector<float> gwl, gwr, gb;            // gradients, padded like wl_n, wr_n, b
  };
  std::vector<Layer> layer_;
  int64_t off_head_w_ = 0, off_head_b_ = 0;
  Batch batch_;
};

//! The paper's loss: mean |pred - y| over n predictions, and its derivative into dpred.
float mae(const float* pred, const float* y, int n, float* dpred);

}  // namespace antplan::sage
