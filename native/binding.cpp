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

#include "planner.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace {

using I64Mat = nb::ndarray<const int64_t, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using I32Mat = nb::ndarray<const int32_t, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using I32Vec = nb::ndarray<const int32_t, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

constexpr int kAbiVersion = 1;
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

}  // namespace

NB_MODULE(_native, m) {
  m.doc() = "antplan native exact planner: A* over pick-and-place macro steps (C++17).";
  m.def("abi_version", []() { return kAbiVersion; }, "Version of the native planner's Python ABI.");
  m.attr("DEFAULT_MAX_NODES") = kDefaultMaxNodes;

  nb::class_<PyGoal>(m, "Goal", "A goal compiled for one Problem (create with Problem.goal).")
      .def_prop_ro("n_goal_blocks", [](const PyGoal& g) { return g.g.k; });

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
           "the GIL is released and the work is split over `threads` threads.");
}
