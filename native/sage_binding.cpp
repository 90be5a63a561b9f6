// Python binding of the native SAGE training engine (module antplan._sage), built with nanobind.
// Every input is validated here; bad input raises ValueError, never crashes. A Net runs one call
// at a time: a call from another thread while train_mae or predict runs (without the GIL) is
// refused.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

#include "sage.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using antplan::sage::Graphs;
using antplan::sage::Net;

namespace {

using F32Mat = nb::ndarray<const float, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using F32Vec = nb::ndarray<const float, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using I64Mat = nb::ndarray<const int64_t, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using I64Vec = nb::ndarray<const int64_t, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using F32Out = nb::ndarray<nb::numpy, float, nb::ndim<1>>;

constexpr int kAbiVersion = 1;

F32Out to_numpy(std::vector<float>&& v) {
  auto* data = new std::vector<float>(std::move(v));
  nb::capsule owner(data, [](void* q) noexcept { delete static_cast<std::vector<float>*>(q); });
  return F32Out(data->data(), {data->size()}, owner);
}

bool avx2_supported() {
#if defined(__x86_64__) || defined(__i386__)
  return __builtin_cpu_supports("avx2");
#else
  return false;
#endif
}

Graphs* make_graphs(F32Mat x, I64Mat edge_index, I64Vec node_ptr, I64Vec edge_ptr) {
  if (edge_index.shape(0) != 2) throw std::invalid_argument("edge_index must have 2 rows");
  auto* g = new Graphs;
  g->features = int(x.shape(1));
  g->x.assign(x.data(), x.data() + x.shape(0) * x.shape(1));
  const size_t e = edge_index.shape(1);
  g->src.resize(e);
  g->dst.resize(e);
  for (size_t i = 0; i < e; ++i) {
    const int64_t s = edge_index(0, i), d = edge_index(1, i);
    g->src[i] = int32_t(s < 0 || s > INT32_MAX ? -1 : s);
    g->dst[i] = int32_t(d < 0 || d > INT32_MAX ? -1 : d);
  }
  g->node_ptr.assign(node_ptr.data(), node_ptr.data() + node_ptr.shape(0));
  g->edge_ptr.assign(edge_ptr.data(), edge_ptr.data() + edge_ptr.shape(0));
  const std::string err = g->check();
  if (!err.empty()) {
    delete g;
    throw std::invalid_argument("graphs: " + err);
  }
  return g;
}

void check_ids(const Net& net, const Graphs& g, const int64_t* ids, size_t n) {
  if (g.features != net.shape().widths[0])
    throw std::invalid_argument("graphs have " + std::to_string(g.features) +
                                " feature columns, the model reads " +
                                std::to_string(net.shape().widths[0]));
  for (size_t i = 0; i < n; ++i)
    if (ids[i] < 0 || ids[i] >= g.size())
      throw std::invalid_argument("graph id " + std::to_string(ids[i]) + " out of range [0, " +
                                  std::to_string(g.size()) + ")");
}

void check_length(const char* what, size_t got, size_t want) {
  if (got != want)
    throw std::invalid_argument(std::string(what) + " has " + std::to_string(got) +
                                " entries, expected " + std::to_string(want));
}

struct PyNet {
  Net net;
  int last_batch = 0;  // graphs of the last forward (backward needs as many gradients)
  std::atomic<bool> busy{false};
};

//! Marks a Net busy for the scope of a call; a second call meanwhile is a ValueError.
class Busy {
 public:
  explicit Busy(PyNet& n) : n_(n) {
    if (n_.busy.exchange(true)) throw std::invalid_argument("Net: busy in another thread");
  }
  ~Busy() { n_.busy.store(false); }
  Busy(const Busy&) = delete;
  Busy& operator=(const Busy&) = delete;

 private:
  PyNet& n_;
};

F32Out forward(PyNet& self, const Graphs& g, I64Vec ids) {
  Busy busy(self);
  const size_t n = ids.shape(0);
  if (n < 1 || n > (1u << 20)) throw std::invalid_argument("forward: 1 to 2^20 graph ids");
  check_ids(self.net, g, ids.data(), n);
  std::vector<float> pred(n);
  self.net.forward(g, ids.data(), int(n), pred.data());
  self.last_batch = int(n);
  return to_numpy(std::move(pred));
}

void backward(PyNet& self, F32Vec dpred) {
  Busy busy(self);
  if (self.last_batch == 0) throw std::invalid_argument("backward: call forward first");
  check_length("dpred", dpred.shape(0), size_t(self.last_batch));
  self.net.backward(dpred.data());
}

F32Out predict(PyNet& self, const Graphs& g, I64Vec ids) {
  Busy busy(self);
  const size_t n = ids.shape(0);
  check_ids(self.net, g, ids.data(), n);
  std::vector<float> out(n);
  {
    nb::gil_scoped_release release;
    self.net.predict(g, ids.data(), int64_t(n), out.data());
  }
  self.last_batch = 0;  // predict overwrote the activations
  return to_numpy(std::move(out));
}

nb::tuple train_mae(PyNet& self, const Graphs& g, I64Vec order, F32Vec y, int batch, int64_t k0,
                    int64_t k1) {
  Busy busy(self);
  const size_t n = order.shape(0);
  check_ids(self.net, g, order.data(), n);
  check_length("y", y.shape(0), size_t(g.size()));
  if (batch < 1 || batch > (1 << 20)) throw std::invalid_argument("batch must be in [1, 2^20]");
  const int64_t steps = (int64_t(n) + batch - 1) / batch;
  if (k0 < 0 || k0 > k1 || k1 > steps)
    throw std::invalid_argument("steps [" + std::to_string(k0) + ", " + std::to_string(k1) +
                                ") outside the epoch's " + std::to_string(steps));
  antplan::sage::StepsResult r;
  {
    nb::gil_scoped_release release;
    r = self.net.train_mae(g, order.data(), int64_t(n), y.data(), batch, k0, k1);
  }
  self.last_batch = 0;
  return nb::make_tuple(r.abs_sum, r.failed_step, r.failed_loss);
}

void set_params(PyNet& self, F32Vec p) {
  Busy busy(self);
  check_length("params", p.shape(0), size_t(self.net.n_params()));
  self.net.set_params(p.data());
}

void set_grad(PyNet& self, F32Vec g) {
  Busy busy(self);
  check_length("grad", g.shape(0), size_t(self.net.n_params()));
  self.net.set_grad(g.data());
}

void set_adam_state(PyNet& self, F32Vec m, F32Vec v, int64_t step) {
  Busy busy(self);
  const size_t n = size_t(self.net.n_params());
  check_length("exp_avg", m.shape(0), n);
  check_length("exp_avg_sq", v.shape(0), n);
  self.net.set_step_count(step);
  self.net.exp_avg().assign(m.data(), m.data() + n);
  self.net.exp_avg_sq().assign(v.data(), v.data() + n);
}

PyNet* make_net(std::vector<int> widths, bool mean_add, float slope, double lr, double beta1,
                double beta2, double eps, const std::string& isa) {
  bool avx2 = avx2_supported();
  if (isa == "baseline") {
    avx2 = false;
  } else if (isa == "avx2") {
    if (!avx2) throw std::invalid_argument("isa 'avx2': this CPU has no AVX2");
  } else if (isa != "auto") {
    throw std::invalid_argument("isa must be 'auto', 'avx2' or 'baseline', got '" + isa + "'");
  }
  if (!(lr > 0) || !(beta1 >= 0 && beta1 < 1) || !(beta2 >= 0 && beta2 < 1) || !(eps >= 0))
    throw std::invalid_argument("adam: need lr > 0, 0 <= beta1, beta2 < 1 and eps >= 0");
  antplan::sage::Shape shape{std::move(widths), mean_add, slope};
  return new PyNet{Net(std::move(shape), {lr, beta1, beta2, eps}, avx2)};
}

}  // namespace

NB_MODULE(_sage, m) {
  m.doc() = "antplan native training engine of the SAGE model: forward, backward, Adam (C++17).";
  m.def("abi_version", []() { return kAbiVersion; }, "Version of the engine's Python ABI.");
  m.def("avx2_supported", &avx2_supported, "Whether this CPU runs the AVX2 code path.");
  m.def(
      "mae",
      [](F32Vec pred, F32Vec y) {
        const size_t n = pred.shape(0);
        check_length("y", y.shape(0), n);
        if (n < 1) throw std::invalid_argument("mae: no predictions");
        std::vector<float> d(n);
        const float loss = antplan::sage::mae(pred.data(), y.data(), int(n), d.data());
        return nb::make_tuple(loss, to_numpy(std::move(d)));
      },
      "pred"_a, "y"_a, "(mean |pred - y|, its gradient by pred), in float32.");

  nb::class_<Graphs>(m, "Graphs", "A set of graphs (validated on creation).")
      .def(nb::new_(&make_graphs), "x"_a, "edge_index"_a, "node_ptr"_a, "edge_ptr"_a)
      .def_prop_ro("size", &Graphs::size)
      .def_prop_ro("features", [](const Graphs& g) { return g.features; });

  nb::class_<PyNet>(m, "Net", "A SAGE model's parameters, Adam state and batch activations.")
      .def(nb::new_(&make_net), "widths"_a, "mean_add"_a, "slope"_a, "lr"_a, "beta1"_a,
           "beta2"_a, "eps"_a, "isa"_a = "auto")
      .def_prop_ro("isa", [](const PyNet& s) { return s.net.avx2() ? "avx2" : "baseline"; })
      .def_prop_ro("n_params", [](const PyNet& s) { return s.net.n_params(); })
      .def("params", [](const PyNet& s) { return to_numpy(std::vector<float>(s.net.params())); })
      .def("set_params", &set_params, "params"_a)
      .def("grad", [](const PyNet& s) { return to_numpy(std::vector<float>(s.net.grad())); })
      .def("set_grad", &set_grad, "grad"_a)
      .def("adam_state",
           [](PyNet& s) {
             return nb::make_tuple(to_numpy(std::vector<float>(s.net.exp_avg())),
                                   to_numpy(std::vector<float>(s.net.exp_avg_sq())),
                                   s.net.step_count());
           })
      .def("set_adam_state", &set_adam_state, "exp_avg"_a, "exp_avg_sq"_a, "step"_a)
      .def("forward", &forward, "graphs"_a, "ids"_a,
           "Predictions of graphs ids (activations kept for backward).")
      .def("backward", &backward, "dpred"_a, "Gradients of the loss with derivative dpred.")
      .def(
          "adam_step",
          [](PyNet& s) {
            Busy busy(s);
            s.net.adam_step();
          },
          "One Adam update with grad().")
      .def("predict", &predict, "graphs"_a, "ids"_a, "Predictions (no activations kept).")
      .def("train_mae", &train_mae, "graphs"_a, "order"_a, "y"_a, "batch"_a, "k0"_a, "k1"_a,
           "Steps k0..k1-1 of an epoch (MAE + Adam): (sum of |error|, failed step, its loss).");
}
