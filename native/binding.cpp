// Python binding of the native exact planner (module antplan._native), built with nanobind.
// Every input is validated here; bad input raises ValueError / TypeError, never crashes.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <atomic>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "oracle.hpp"
#include "planner.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace {

using I64Mat = nb::ndarray<const int64_t, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using I32Mat = nb::ndarray<const int32_t, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using I32Vec = nb::ndarray<const int32_t, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using F32Mat = nb::ndarray<const float, nb::ndim<2>, nb::c_contig, nb::device::cpu>;

constexpr int kAbiVersion = 2;
constexpr int64_t kDefaultMaxNodes = 5'000'000;

struct PyProblem {
  antplan::Problem p;
};

struct PyGoal {
  antplan::CompiledGoal g;
  const PyProblem* owner;
};

PyProblem* make_problem(I64Mat cost, I32Vec loc_region, int n_regions, int n_blocks,
                        int64_t pick_place) {
  const size_t P = cost.shape(0);
  if (cost.shape(1) != P) throw std::invalid_argument("move cost matrix must be square");
  if (P < 2 || P > size_t(antplan::kMaxLocations + 1))
    throw std::invalid_argument("move cost matrix must have between 2 and 64 places");
  if (loc_region.shape(0) != P - 1)
    throw std::invalid_argument("location_region has " + std::to_string(loc_region.shape(0)) +
                                " entries, expected one per location (" + std::to_string(P - 1) +
                                ")");
  return new PyProblem{antplan::Problem(cost.data(), int(P), loc_region.data(), n_regions,
                                        n_blocks, pick_place)};
}

void check_goal_owner(const PyProblem& self, const PyGoal* g) {
  if (g == nullptr) throw std::invalid_argument("goal must not be None");
  if (g->owner != &self)
    throw std::invalid_argument("goal was compiled for a different environment");
}

nb::tuple solve(const PyProblem& self, std::vector<int32_t> blocks, int robot, int held,
                const PyGoal* goal, bool want_plan, int64_t max_nodes) {
  check_goal_owner(self, goal);
  if (max_nodes < 1) throw std::invalid_argument("max_nodes must be positive");
  const std::string err = antplan::check_state(self.p, blocks.data(), int(blocks.size()), robot, held);
  if (!err.empty()) throw std::invalid_argument("state: " + err);
  antplan::Result r;
  {
    nb::gil_scoped_release release;
    r = antplan::solve(self.p, goal->g, blocks.data(), robot, held, want_plan, max_nodes);
  }
  nb::list macros;
  for (const auto& m : r.macros) macros.append(nb::make_tuple(int(m.first), int(m.second)));
  return nb::make_tuple(r.cost, macros, r.expanded, r.generated);
}

nb::ndarray<nb::numpy, int64_t, nb::ndim<2>> costs(const PyProblem& self, I32Mat blocks,
                                                   I32Vec robot, I32Vec held,
                                                   std::vector<const PyGoal*> goals, int threads,
                                                   int64_t max_nodes) {
  const size_t N = blocks.shape(0), n = blocks.shape(1), T = goals.size();
  if (robot.shape(0) != N || held.shape(0) != N)
    throw std::invalid_argument("blocks, robot and held must have one row per state (" +
                                std::to_string(N) + ")");
  if (int(n) != self.p.n_blocks)
    throw std::invalid_argument("blocks has " + std::to_string(n) + " columns, the environment has " +
                                std::to_string(self.p.n_blocks) + " blocks");
  if (threads < 1 || threads > 1024) throw std::invalid_argument("threads must be in [1, 1024]");
  if (max_nodes < 1) throw std::invalid_argument("max_nodes must be positive");
  for (const PyGoal* g : goals) check_goal_owner(self, g);
  const int32_t* B = blocks.data();
  const int32_t* R = robot.data();
  const int32_t* H = held.data();
  for (size_t i = 0; i < N; ++i) {
    const std::string err = antplan::check_state(self.p, B + i * n, int(n), R[i], H[i]);
    if (!err.empty()) throw std::invalid_argument("state " + std::to_string(i) + ": " + err);
  }
  std::unique_ptr<int64_t[]> out(new int64_t[N * T > 0 ? N * T : 1]);
  int64_t* O = out.get();
  std::string error;
  {
    nb::gil_scoped_release release;
    std::atomic<size_t> next{0};
    std::mutex mu;
    const size_t total = N * T;
    auto work = [&]() {
      try {
        for (;;) {
          const size_t start = next.fetch_add(16);
          if (start >= total) break;
          const size_t stop = std::min(total, start + 16);
          for (size_t q = start; q < stop; ++q) {
            const size_t i = q / T, j = q % T;
            O[q] = antplan::solve(self.p, goals[j]->g, B + i * n, R[i], H[i], false, max_nodes).cost;
          }
        }
      } catch (const std::exception& exc) {
        std::lock_guard<std::mutex> lock(mu);
        if (error.empty()) error = exc.what();
        next.store(total);
      }
    };
    const int nt = int(std::min<size_t>(size_t(threads), std::max<size_t>(total / 16, 1)));
    std::vector<std::thread> pool;
    for (int t = 1; t < nt; ++t) pool.emplace_back(work);
    work();
    for (auto& th : pool) th.join();
  }
  if (!error.empty()) throw std::runtime_error(error);
  int64_t* data = out.release();
  nb::capsule owner(data, [](void* q) noexcept { delete[] static_cast<int64_t*>(q); });
  return nb::ndarray<nb::numpy, int64_t, nb::ndim<2>>(data, {N, T}, owner);
}

using I32Out = nb::ndarray<nb::numpy, int32_t, nb::ndim<2>>;

nb::tuple int_tuple(const std::vector<int32_t>& v) {
  nb::tuple t = nb::steal<nb::tuple>(PyTuple_New(Py_ssize_t(v.size())));
  for (size_t i = 0; i < v.size(); ++i) PyTuple_SET_ITEM(t.ptr(), i, PyLong_FromLong(v[i]));
  return t;
}

nb::list macro_list(const std::vector<antplan::Macro>& macros) {
  nb::list out;
  for (const auto& m : macros) out.append(nb::make_tuple(int(m.first), int(m.second)));
  return out;
}

I32Out rows_array(std::vector<int32_t>&& rows, size_t width) {
  auto* data = new std::vector<int32_t>(std::move(rows));
  nb::capsule owner(data, [](void* q) noexcept { delete static_cast<std::vector<int32_t>*>(q); });
  return I32Out(data->data(), {data->size() / width, width}, owner);
}

//! Solve, then where the plan ends: (cost, macros, end blocks, end robot, end held); the end is
//! the start state unless solved.
nb::tuple plan_and_end(const PyProblem& self, std::vector<int32_t>& blocks, int& robot, int& held,
                       const antplan::CompiledGoal& g, int64_t max_nodes, antplan::Result& r,
                       std::vector<int>& order) {
  if (max_nodes < 1) throw std::invalid_argument("max_nodes must be positive");
  const std::string err =
      antplan::check_state(self.p, blocks.data(), int(blocks.size()), robot, held);
  if (!err.empty()) throw std::invalid_argument("state: " + err);
  {
    nb::gil_scoped_release release;
    r = antplan::solve(self.p, g, blocks.data(), robot, held, true, max_nodes);
  }
  if (r.cost >= 0) order = antplan::macro_end(self.p, blocks, robot, held, r.macros);
  return nb::make_tuple(r.cost, macro_list(r.macros), int_tuple(blocks), robot, held);
}

//! The gym's decision step for one task: the myopic plan and Alg. 1's candidates in one call.
nb::tuple decide(const PyProblem& self, std::vector<int32_t> blocks, int robot, int held,
                 const PyGoal* goal, I32Vec target, int limit, int keep, int64_t max_nodes) {
  check_goal_owner(self, goal);
  const size_t n = size_t(self.p.n_blocks);
  if (target.shape(0) != n) throw std::invalid_argument("target must have one entry per block");
  for (size_t b = 0; b < n; ++b)
    if (target(b) < -1 || target(b) >= self.p.n_regions)
      throw std::invalid_argument("target region out of range");
  if (limit < 1 || keep < 0) throw std::invalid_argument("limit must be >= 1 and keep >= 0");
  const std::vector<int32_t> start = blocks;
  antplan::Result r;
  std::vector<int> moving;
  nb::tuple plan = plan_and_end(self, blocks, robot, held, goal->g, max_nodes, r, moving);
  antplan::Candidates c;
  if (r.cost >= 0)
    c = antplan::alternate_goal_states(self.p, start.data(), blocks.data(), robot, moving,
                                       target.data(), limit, keep);
  return nb::make_tuple(plan, c.total, c.capped, rows_array(std::move(c.rows), n + 1));
}

//! An optimal plan to an exact state (every block with a location at it) and where it ends.
nb::tuple solve_to(const PyProblem& self, std::vector<int32_t> blocks, int robot, int held,
                   I32Vec target, int64_t max_nodes) {
  const int n = self.p.n_blocks;
  if (int(target.shape(0)) != n) throw std::invalid_argument("target must have one entry per block");
  const std::vector<int32_t> none(size_t(n), -1);
  const antplan::CompiledGoal g(self.p, none.data(), target.data(), n, false);
  antplan::Result r;
  std::vector<int> moving;
  return plan_and_end(self, blocks, robot, held, g, max_nodes, r, moving);
}

//! The search heuristic of every state for every goal: admissible lower bounds of `costs`,
//! shape (states, goals), int64 (no search).
nb::ndarray<nb::numpy, int64_t, nb::ndim<2>> lower_bounds(const PyProblem& self, I32Mat blocks,
                                                          I32Vec robot, I32Vec held,
                                                          std::vector<const PyGoal*> goals) {
  const size_t N = blocks.shape(0), n = blocks.shape(1), T = goals.size();
  if (robot.shape(0) != N || held.shape(0) != N)
    throw std::invalid_argument("blocks, robot and held must have one row per state");
  if (int(n) != self.p.n_blocks) throw std::invalid_argument("blocks: wrong number of columns");
  for (const PyGoal* g : goals) check_goal_owner(self, g);
  const int32_t *B = blocks.data(), *R = robot.data(), *H = held.data();
  for (size_t i = 0; i < N; ++i) {
    const std::string err = antplan::check_state(self.p, B + i * n, int(n), R[i], H[i]);
    if (!err.empty()) throw std::invalid_argument("state " + std::to_string(i) + ": " + err);
  }
  auto* data = new int64_t[N * T > 0 ? N * T : 1];
  for (size_t i = 0; i < N; ++i)
    for (size_t j = 0; j < T; ++j)
      data[i * T + j] = antplan::lower_bound(self.p, goals[j]->g, B + i * n, R[i], H[i]);
  nb::capsule owner(data, [](void* q) noexcept { delete[] static_cast<int64_t*>(q); });
  return nb::ndarray<nb::numpy, int64_t, nb::ndim<2>>(data, {N, T}, owner);
}

//! Graphs of many hand-empty states (graph.state_graphs without a robot node, vectorised there):
//! (x (B, N, F) float32: the static features with every block's coordinates set to its
//! location's; dynamic (B, 2, 2k) int64: (location, block) then (block, location) per block).
nb::tuple state_graphs_rows(F32Mat x_static, F32Mat place_xy, int first_location, int first_block,
                            int xy, I32Mat blocks) {
  const size_t N = x_static.shape(0), F = x_static.shape(1), P = place_xy.shape(0);
  const size_t B = blocks.shape(0), k = blocks.shape(1);
  if (place_xy.shape(1) != 2 || xy < 0 || size_t(xy) + 2 > F || first_block < 0 ||
      size_t(first_block) + k > N || first_location < 0)
    throw std::invalid_argument("layout indices out of range");
  const int32_t* bl = blocks.data();
  for (size_t q = 0; q < B * k; ++q)
    if (bl[q] < 0 || size_t(bl[q]) >= P || size_t(first_location + bl[q]) >= N)
      throw std::invalid_argument("block location out of range (a held block?)");
  auto* x = new float[B * N * F > 0 ? B * N * F : 1];
  auto* dyn = new int64_t[B * 4 * k > 0 ? B * 4 * k : 1];
  const float *xs = x_static.data(), *pxy = place_xy.data();
  for (size_t b = 0; b < B; ++b) {
    float* xb = x + b * N * F;
    std::copy(xs, xs + N * F, xb);
    int64_t* src = dyn + b * 4 * k;
    int64_t* dst = src + 2 * k;
    for (size_t i = 0; i < k; ++i) {
      const int32_t l = bl[b * k + i];
      xb[(first_block + i) * F + xy] = pxy[2 * l];
      xb[(first_block + i) * F + xy + 1] = pxy[2 * l + 1];
      const int64_t loc = first_location + l, node = int64_t(first_block + i);
      src[i] = loc, dst[i] = node;
      src[k + i] = node, dst[k + i] = loc;
    }
  }
  nb::capsule ox(x, [](void* q) noexcept { delete[] static_cast<float*>(q); });
  nb::capsule od(dyn, [](void* q) noexcept { delete[] static_cast<int64_t*>(q); });
  return nb::make_tuple(nb::ndarray<nb::numpy, float, nb::ndim<3>>(x, {B, N, F}, ox),
                        nb::ndarray<nb::numpy, int64_t, nb::ndim<3>>(dyn, {B, 2, 2 * k}, od));
}

//! Admissible lower bounds of solve_to's cost from one state to many exact placements (the
//! search heuristic of each; no search): (N,) int64.
nb::ndarray<nb::numpy, int64_t, nb::ndim<1>> bounds_to_many(const PyProblem& self,
                                                            std::vector<int32_t> blocks, int robot,
                                                            int held, I32Mat targets) {
  const int n = self.p.n_blocks;
  const size_t N = targets.shape(0);
  if (int(targets.shape(1)) != n) throw std::invalid_argument("targets: one column per block");
  const std::string err = antplan::check_state(self.p, blocks.data(), int(blocks.size()), robot, held);
  if (!err.empty()) throw std::invalid_argument("state: " + err);
  const std::vector<int32_t> none(size_t(n), -1);
  auto* out = new int64_t[N > 0 ? N : 1];
  for (size_t i = 0; i < N; ++i) {
    const antplan::CompiledGoal g(self.p, none.data(), targets.data() + i * n, n, false);
    out[i] = antplan::lower_bound(self.p, g, blocks.data(), robot, held);
  }
  nb::capsule o(out, [](void* q) noexcept { delete[] static_cast<int64_t*>(q); });
  return nb::ndarray<nb::numpy, int64_t, nb::ndim<1>>(out, {N}, o);
}

//! solve_to for many exact placements from one state, costs and ends only: (costs (N,) int64,
//! ends (N, n_blocks + 2) int32: end blocks, robot, held); an unsolved row ends at the start.
nb::tuple solve_to_many(const PyProblem& self, std::vector<int32_t> blocks, int robot, int held,
                        I32Mat targets, int64_t max_nodes) {
  const int n = self.p.n_blocks;
  const size_t N = targets.shape(0);
  if (int(targets.shape(1)) != n) throw std::invalid_argument("targets: one column per block");
  if (max_nodes < 1) throw std::invalid_argument("max_nodes must be positive");
  const std::string err = antplan::check_state(self.p, blocks.data(), int(blocks.size()), robot, held);
  if (!err.empty()) throw std::invalid_argument("state: " + err);
  const std::vector<int32_t> none(size_t(n), -1);
  std::vector<antplan::CompiledGoal> goals;
  goals.reserve(N);
  for (size_t i = 0; i < N; ++i)
    goals.emplace_back(self.p, none.data(), targets.data() + i * n, n, false);
  auto* cost = new int64_t[N > 0 ? N : 1];
  const size_t w = size_t(n) + 2;
  auto* ends = new int32_t[N * w > 0 ? N * w : 1];
  {
    nb::gil_scoped_release release;
    for (size_t i = 0; i < N; ++i) {
      const antplan::Result r =
          antplan::solve(self.p, goals[i], blocks.data(), robot, held, true, max_nodes);
      std::vector<int32_t> b = blocks;
      int rb = robot, hd = held;
      if (r.cost >= 0) antplan::macro_end(self.p, b, rb, hd, r.macros);
      cost[i] = r.cost;
      std::copy(b.begin(), b.end(), ends + i * w);
      ends[i * w + n] = rb;
      ends[i * w + n + 1] = hd;
    }
  }
  nb::capsule oc(cost, [](void* q) noexcept { delete[] static_cast<int64_t*>(q); });
  nb::capsule oe(ends, [](void* q) noexcept { delete[] static_cast<int32_t*>(q); });
  return nb::make_tuple(nb::ndarray<nb::numpy, int64_t, nb::ndim<1>>(cost, {N}, oc),
                        nb::ndarray<nb::numpy, int32_t, nb::ndim<2>>(ends, {N, w}, oe));
}


//! One hand-empty state's GNN graph from its environment's layout (graph.single_state_graph's
//! common path): (x, kinds, links), x the static features with every block's coordinates
//! (columns xy, xy + 1) set to its location's, links the static ones then (location, block) and
//! (block, location) per block, kinds 0 for static links and 1 for the state's own.
nb::tuple state_graph(F32Mat x_static, F32Mat place_xy, I64Mat static_links, int first_location,
                      int first_block, int xy, std::vector<int32_t> blocks) {
  const size_t N = x_static.shape(0), F = x_static.shape(1), S = static_links.shape(0);
  const size_t k = blocks.size(), P = place_xy.shape(0);
  if (static_links.shape(1) != 2 || place_xy.shape(1) != 2)
    throw std::invalid_argument("static links and place coordinates must have two columns");
  if (xy < 0 || size_t(xy) + 2 > F || first_block < 0 || size_t(first_block) + k > N ||
      first_location < 0)
    throw std::invalid_argument("layout indices out of range");
  for (int32_t l : blocks)
    if (l < 0 || size_t(l) >= P || size_t(first_location + l) >= N)
      throw std::invalid_argument("block location out of range (a held block?)");
  auto* x = new float[N * F];
  std::copy(x_static.data(), x_static.data() + N * F, x);
  const float* pxy = place_xy.data();
  for (size_t b = 0; b < k; ++b) {
    x[(first_block + b) * F + xy] = pxy[2 * blocks[b]];
    x[(first_block + b) * F + xy + 1] = pxy[2 * blocks[b] + 1];
  }
  const size_t E = S + 2 * k;
  auto* links = new int64_t[E * 2];
  auto* kinds = new int64_t[E > 0 ? E : 1];
  std::copy(static_links.data(), static_links.data() + S * 2, links);
  for (size_t b = 0; b < k; ++b) {
    const int64_t loc = first_location + blocks[b], node = int64_t(first_block + b);
    links[2 * (S + b)] = loc;
    links[2 * (S + b) + 1] = node;
    links[2 * (S + k + b)] = node;
    links[2 * (S + k + b) + 1] = loc;
  }
  for (size_t e = 0; e < E; ++e) kinds[e] = e < S ? 0 : 1;
  nb::capsule ox(x, [](void* q) noexcept { delete[] static_cast<float*>(q); });
  nb::capsule ol(links, [](void* q) noexcept { delete[] static_cast<int64_t*>(q); });
  nb::capsule ok(kinds, [](void* q) noexcept { delete[] static_cast<int64_t*>(q); });
  return nb::make_tuple(nb::ndarray<nb::numpy, float, nb::ndim<2>>(x, {N, F}, ox),
                        nb::ndarray<nb::numpy, int64_t, nb::ndim<1>>(kinds, {E}, ok),
                        nb::ndarray<nb::numpy, int64_t, nb::ndim<2>>(links, {E, 2}, ol));
}

//! Every goal's optimal plan from one state and its waypoints: (counts (G,) int32, -1 where
//! unsolvable; rows (W, n_blocks + 1) int32: blocks then robot; costs (W,) int64; n_actions (W,)
//! int32), the waypoints of goal 0 first.
nb::tuple waypoints_many(const PyProblem& self, std::vector<int32_t> blocks, int robot, int held,
                         std::vector<const PyGoal*> goals, int64_t max_nodes) {
  for (const PyGoal* g : goals) check_goal_owner(self, g);
  if (max_nodes < 1) throw std::invalid_argument("max_nodes must be positive");
  const std::string err = antplan::check_state(self.p, blocks.data(), int(blocks.size()), robot, held);
  if (!err.empty()) throw std::invalid_argument("state: " + err);
  const size_t n = blocks.size();
  std::vector<int32_t> counts, rows, acts;
  std::vector<int64_t> costs;
  bool limit = false;
  {
    nb::gil_scoped_release release;
    for (const PyGoal* g : goals) {
      const antplan::Result r = antplan::solve(self.p, g->g, blocks.data(), robot, held, true, max_nodes);
      limit = limit || r.cost == -2;
      if (r.cost < 0) {
        counts.push_back(-1);
        continue;
      }
      const auto ways = antplan::waypoints(self.p, blocks, robot, held, r.macros);
      counts.push_back(int32_t(ways.size()));
      for (const antplan::Waypoint& w : ways) {
        rows.insert(rows.end(), w.blocks.begin(), w.blocks.end());
        rows.push_back(w.robot);
        costs.push_back(w.cost);
        acts.push_back(w.n_actions);
      }
    }
  }
  if (limit) throw std::runtime_error("search node limit exceeded");
  auto vec = [](auto&& v) {
    using T = typename std::decay_t<decltype(v)>::value_type;
    auto* d = new std::vector<T>(std::move(v));
    nb::capsule o(d, [](void* q) noexcept { delete static_cast<std::vector<T>*>(q); });
    return nb::ndarray<nb::numpy, T, nb::ndim<1>>(d->data(), {d->size()}, o);
  };
  return nb::make_tuple(vec(std::move(counts)), rows_array(std::move(rows), n + 1),
                        vec(std::move(costs)), vec(std::move(acts)));
}

//! The exact V_AP of one environment's tasks with its memo (hill-climbing's fused path).
struct PyOracle {
  antplan::Oracle o;
  nb::object keep;  // the Problem and the goals the oracle points into
};

PyOracle* make_oracle(nb::handle self_obj, const PyProblem& self,
                      std::vector<const PyGoal*> goals, std::vector<double> probs,
                      int64_t max_nodes, int64_t memo_states) {
  if (goals.size() != probs.size() || goals.empty())
    throw std::invalid_argument("oracle: one probability per goal, at least one goal");
  if (max_nodes < 1 || memo_states < 1)
    throw std::invalid_argument("oracle: max_nodes and memo_states must be positive");
  nb::list keep;
  keep.append(self_obj);
  std::vector<const antplan::CompiledGoal*> compiled;
  for (const PyGoal* g : goals) {
    check_goal_owner(self, g);
    compiled.push_back(&g->g);
    keep.append(nb::find(g));
  }
  return new PyOracle{antplan::Oracle{&self.p, std::move(compiled), std::move(probs), max_nodes,
                                      size_t(memo_states), {}},
                      keep};
}

//! (initial value, trace (rounds,) float64, moves [(round, task, cost, n_actions, macros)],
//! end blocks, end robot, end held) of _climb_exact from a state.
nb::tuple climb(PyOracle& self, std::vector<int32_t> blocks, int robot, int held,
                std::vector<int32_t> drawn) {
  const antplan::Problem& p = *self.o.problem;
  const std::string err = antplan::check_state(p, blocks.data(), int(blocks.size()), robot, held);
  if (!err.empty()) throw std::invalid_argument("state: " + err);
  antplan::ClimbResult r;
  {
    nb::gil_scoped_release release;
    r = self.o.climb(blocks, robot, held, drawn);
  }
  nb::list moves;
  for (const antplan::Move& mv : r.moves)
    moves.append(nb::make_tuple(mv.round, mv.task, mv.cost, mv.n_actions, macro_list(mv.plan)));
  auto* trace = new std::vector<double>(std::move(r.trace));
  nb::capsule owner(trace, [](void* q) noexcept { delete static_cast<std::vector<double>*>(q); });
  nb::ndarray<nb::numpy, double, nb::ndim<1>> tr(trace->data(), {trace->size()}, owner);
  return nb::make_tuple(r.initial, tr, moves, int_tuple(r.blocks), r.robot, r.held);
}

//! The oracle's decision (Oracle::decide): (myopic (cost, macros, end_blocks, end_robot,
//! end_held), total, capped, chosen, estimate, myopic_estimate, cost, macros, blocks, robot).
nb::tuple oracle_decide(PyOracle& self, std::vector<int32_t> blocks, int robot, int held,
                        const PyGoal* goal, I32Vec target, int limit, double weight) {
  const antplan::Problem& p = *self.o.problem;
  if (goal == nullptr) throw std::invalid_argument("goal must not be None");
  if (&goal->owner->p != self.o.problem)
    throw std::invalid_argument("goal was compiled for a different environment");
  if (target.shape(0) != size_t(p.n_blocks))
    throw std::invalid_argument("target must have one entry per block");
  for (size_t b = 0; b < size_t(p.n_blocks); ++b)
    if (target(b) < -1 || target(b) >= p.n_regions)
      throw std::invalid_argument("target region out of range");
  if (limit < 1 || !(weight > 0)) throw std::invalid_argument("limit >= 1 and weight > 0");
  const std::string err = antplan::check_state(p, blocks.data(), int(blocks.size()), robot, held);
  if (!err.empty()) throw std::invalid_argument("state: " + err);
  antplan::Decision d;
  {
    nb::gil_scoped_release release;
    d = self.o.decide(blocks, robot, held, goal->g, target.data(), limit, weight);
  }
  nb::tuple myopic = nb::make_tuple(d.plan.cost, macro_list(d.plan.macros), int_tuple(d.end_blocks),
                                    d.end_robot, d.end_held);
  return nb::make_tuple(myopic, d.total, d.capped, d.chosen, d.estimate, d.myopic_estimate,
                        d.cost, macro_list(d.macros), int_tuple(d.blocks), d.robot);
}

}  // namespace

NB_MODULE(_native, m) {
  m.doc() = "antplan native exact planner: A* over pick-and-place macro steps (C++17).";
  m.def("abi_version", []() { return kAbiVersion; }, "Version of the native planner's Python ABI.");
  m.attr("DEFAULT_MAX_NODES") = kDefaultMaxNodes;
  m.def("state_graphs_rows", &state_graphs_rows, "x_static"_a, "place_xy"_a, "first_location"_a,
        "first_block"_a, "xy"_a, "blocks"_a,
        "Hand-empty states' graphs: (x (B, N, F) float32, dynamic (B, 2, 2k) int64).");
  m.def("state_graph", &state_graph, "x_static"_a, "place_xy"_a, "static_links"_a,
        "first_location"_a, "first_block"_a, "xy"_a, "blocks"_a,
        "One hand-empty state's graph: (x (N, F) float32, kinds (E,) int64, links (E, 2) int64).");

  nb::class_<PyGoal>(m, "Goal", "A goal compiled for one Problem (create with Problem.goal).")
      .def_prop_ro("n_goal_blocks", [](const PyGoal& g) { return g.g.k; });

  nb::register_exception_translator([](const std::exception_ptr& p, void*) {
    try {
      std::rethrow_exception(p);
    } catch (const antplan::unsolvable_task& e) {
      PyErr_SetString(PyExc_LookupError, e.what());
    }
  });

  nb::class_<PyOracle>(m, "Oracle", "The exact V_AP of an environment's tasks (Problem.oracle).")
      .def("climb", &climb, "blocks"_a, "robot"_a, "held"_a, "drawn"_a,
           "Hill-climbing on the exact V_AP over the rounds' tasks `drawn` (prepare.py's\n"
           "_climb_exact): (initial, trace, moves, end_blocks, end_robot, end_held); a task\n"
           "unsolvable from some state raises LookupError('task J is unsolvable').")
      .def("decide", &oracle_decide, "blocks"_a, "robot"_a, "held"_a, "goal"_a, "target"_a,
           "limit"_a, "weight"_a,
           "The oracle's decision for one task (Alg. 1, exact V_AP, cost + weight V):\n"
           "(myopic (cost, macros, end_blocks, end_robot, end_held), total, capped, chosen,\n"
           "estimate, myopic_estimate, cost, macros, blocks, robot); capped: not decided.")
      .def_prop_ro("memo_size", [](const PyOracle& o) { return o.o.memo.size(); });

  nb::class_<PyProblem>(m, "Problem", "One environment compiled once (validated on creation).")
      .def("__init__",
           [](PyProblem* self, I64Mat cost, I32Vec loc_region, int n_regions, int n_blocks,
              int64_t pick_place) {
             std::unique_ptr<PyProblem> tmp(make_problem(cost, loc_region, n_regions, n_blocks, pick_place));
             new (self) PyProblem{std::move(tmp->p)};
           },
           "cost"_a, "location_region"_a, "n_regions"_a, "n_blocks"_a, "pick_place"_a)
      .def_prop_ro("n_locations", [](const PyProblem& s) { return s.p.L; })
      .def_prop_ro("n_blocks", [](const PyProblem& s) { return s.p.n_blocks; })
      .def(
          "goal",
          [](const PyProblem& self, I32Vec region, I32Vec loc, bool hand_empty) {
            if (region.shape(0) != loc.shape(0))
              throw std::invalid_argument("goal region and location arrays differ in length");
            return new PyGoal{antplan::CompiledGoal(self.p, region.data(), loc.data(),
                                                    int(region.shape(0)), hand_empty),
                              &self};
          },
          "region"_a, "location"_a, "hand_empty"_a, nb::keep_alive<0, 1>(),
          "Compile a goal: per block its goal region and exact location (-1 = none).")
      .def("solve", &solve, "blocks"_a, "robot"_a, "held"_a, "goal"_a, "want_plan"_a = true,
           "max_nodes"_a = kDefaultMaxNodes,
           "Optimal macro plan: (cost, [(from, to), ...], expanded, generated); cost -1 if\n"
           "unsolvable, -2 if the node limit was hit; from = -1 places the held block.")
      .def("costs", &costs, "blocks"_a, "robot"_a, "held"_a, "goals"_a, "threads"_a = 1,
           "max_nodes"_a = kDefaultMaxNodes,
           "Optimal costs, shape (states, goals), int64 (-1 unsolvable, -2 node limit);\n"
           "the GIL is released and the work is split over `threads` threads.")
      .def("decide", &decide, "blocks"_a, "robot"_a, "held"_a, "goal"_a, "target"_a, "limit"_a,
           "keep"_a, "max_nodes"_a = kDefaultMaxNodes,
           "The myopic plan and Alg. 1's candidates: ((cost, macros, end_blocks, end_robot,\n"
           "end_held), total, capped, rows (min(total, keep), n_blocks + 1) int32); target[b]\n"
           "is block b's task region or -1; capped: at least `limit` placements (not listed).")
      .def("solve_to", &solve_to, "blocks"_a, "robot"_a, "held"_a, "target"_a,
           "max_nodes"_a = kDefaultMaxNodes,
           "Optimal plan to the exact placement `target` (per block a location, -1 = free):\n"
           "(cost, macros, end_blocks, end_robot, end_held).")
      .def("lower_bounds", &lower_bounds, "blocks"_a, "robot"_a, "held"_a, "goals"_a,
           "Admissible lower bounds of `costs` (the search heuristic), (states, goals) int64.")
      .def(
          "oracle",
          [](nb::handle self_obj, std::vector<const PyGoal*> goals, std::vector<double> probs,
             int64_t max_nodes, int64_t memo_states) {
            return make_oracle(self_obj, nb::cast<const PyProblem&>(self_obj), std::move(goals),
                               std::move(probs), max_nodes, memo_states);
          },
          "goals"_a, "probs"_a, "max_nodes"_a = kDefaultMaxNodes, "memo_states"_a = 100000,
          "The exact V_AP of these goals with these probabilities (an Oracle).")
      .def("waypoints_many", &waypoints_many, "blocks"_a, "robot"_a, "held"_a, "goals"_a,
           "max_nodes"_a = kDefaultMaxNodes,
           "Every goal's optimal plan from one state and its waypoints (after every place):\n"
           "(counts (G,) int32, -1 unsolvable; rows (W, n_blocks + 1) int32; costs (W,) int64;\n"
           "n_actions (W,) int32).")
      .def("bounds_to_many", &bounds_to_many, "blocks"_a, "robot"_a, "held"_a, "targets"_a,
           "Admissible lower bounds of solve_to_many's costs (the search heuristic), (N,) int64.")
      .def("solve_to_many", &solve_to_many, "blocks"_a, "robot"_a, "held"_a, "targets"_a,
           "max_nodes"_a = kDefaultMaxNodes,
           "Optimal plans to many exact placements (rows of `targets`), costs and ends only:\n"
           "(costs (N,) int64, ends (N, n_blocks + 2) int32: blocks, robot, held).");
}
