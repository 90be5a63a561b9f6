// Python binding of the restaurant's exact planner (module antplan._restaurant), nanobind.
// Every input is validated here; bad input raises ValueError / TypeError, never crashes.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <algorithm>
#include <atomic>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "restaurant.hpp"

namespace nb = nanobind;
using namespace nb::literals;
namespace rp = antplan::restaurant;

// A named namespace: nanobind tells types apart by their C++ names, and the blockworld module
// has its own (anonymous-namespace) Problem and Goal types.
namespace antplan_restaurant_binding {

using I64Mat = nb::ndarray<const int64_t, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using I32Mat = nb::ndarray<const int32_t, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using I32Vec = nb::ndarray<const int32_t, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

constexpr int kAbiVersion = 3;
constexpr int64_t kDefaultMemoryLimitMb = 2048;

struct RestaurantPyProblem {
  rp::Problem p;
};

struct RestaurantPyGoal {
  rp::CompiledGoal g;
  const RestaurantPyProblem* owner;
};

void check_goal_owner(const RestaurantPyProblem& self, const RestaurantPyGoal* g) {
  if (g == nullptr) throw std::invalid_argument("goal must not be None");
  if (g->owner != &self)
    throw std::invalid_argument("goal was compiled for a different environment");
}

rp::State checked_state(const std::vector<int32_t>& row, const std::string& what) {
  if (row.size() != size_t(rp::kRowWidth))
    throw std::invalid_argument(what + ": expected " + std::to_string(rp::kRowWidth) +
                                " integers, got " + std::to_string(row.size()));
  const std::string err = rp::check_row(row.data());
  if (!err.empty()) throw std::invalid_argument(what + ": " + err);
  return rp::from_row(row.data());
}

uint16_t object_mask(int64_t m, const char* name) {
  if (m < 0 || m >= (int64_t(1) << rp::kObjects))
    throw std::invalid_argument(std::string(name) + ": object mask out of range");
  return uint16_t(m);
}

RestaurantPyGoal* make_goal(const RestaurantPyProblem& self, I32Vec at, bool hand_free, int64_t water,
                  int64_t coffee, int64_t empty, int64_t clean, int64_t dirty, int64_t clear,
                  bool sandwich, bool fruit, int machine) {
  if (at.shape(0) != size_t(rp::kObjects))
    throw std::invalid_argument("at: expected one entry per object (12)");
  rp::GoalSpec s;
  for (int o = 0; o < rp::kObjects; ++o) {
    if (at(o) < -1 || at(o) >= rp::kContainers)
      throw std::invalid_argument("at[" + std::to_string(o) + "]: expected -1 or a container");
    s.at[size_t(o)] = int8_t(at(o));
  }
  s.hand_free = hand_free;
  s.water = object_mask(water, "water");
  s.coffee = object_mask(coffee, "coffee");
  s.empty = object_mask(empty, "empty");
  s.clean = object_mask(clean, "clean");
  s.dirty = object_mask(dirty, "dirty");
  if (clear < 0 || clear >= (int64_t(1) << rp::kContainers))
    throw std::invalid_argument("clear: container mask out of range");
  s.clear = uint16_t(clear);
  s.sandwich = sandwich;
  s.fruit = fruit;
  if (machine < -1 || machine > 1) throw std::invalid_argument("machine: expected -1, 0 or 1");
  s.machine = machine;
  return new RestaurantPyGoal{rp::CompiledGoal(self.p, s), &self};
}

nb::list steps_list(const std::vector<rp::Step>& plan) {
  nb::list out;
  for (const auto& st : plan) out.append(nb::make_tuple(int(st.op), int(st.a), int(st.b), int(st.c)));
  return out;
}

//! The search limits from the Python arguments (memory in MB, time in seconds, 0: none).
rp::Limits checked_limits(int64_t memory_limit_mb, double time_limit, double weight) {
  if (memory_limit_mb < 1 || memory_limit_mb > (int64_t(1) << 30))
    throw std::invalid_argument("memory_limit_mb must be in [1, 2^30]");
  if (!(time_limit >= 0.0) || time_limit > 1e9)
    throw std::invalid_argument("time_limit must be in [0, 1e9] seconds (0: none)");
  if (!(weight >= 1.0) || weight > 100.0) throw std::invalid_argument("weight must be in [1, 100]");
  rp::Limits lim;
  lim.weight = weight;
  lim.max_bytes = memory_limit_mb << 20;
  lim.max_seconds = time_limit;
  return lim;
}

//! The states of a (N, 20) row matrix, each checked (the first bad one named).
std::vector<rp::State> checked_rows(const I32Mat& rows) {
  if (rows.shape(1) != size_t(rp::kRowWidth))
    throw std::invalid_argument("states: expected " + std::to_string(rp::kRowWidth) +
                                " columns, got " + std::to_string(rows.shape(1)));
  const int32_t* R = rows.data();
  std::vector<rp::State> states(rows.shape(0));
  for (size_t i = 0; i < states.size(); ++i) {
    const std::string err = rp::check_row(R + i * rp::kRowWidth);
    if (!err.empty()) throw std::invalid_argument("state " + std::to_string(i) + ": " + err);
    states[i] = rp::from_row(R + i * rp::kRowWidth);
  }
  return states;
}

nb::tuple solve(const RestaurantPyProblem& self, std::vector<int32_t> row, const RestaurantPyGoal* goal,
                bool want_plan, int64_t memory_limit_mb, double time_limit, double weight) {
  check_goal_owner(self, goal);
  const rp::Limits lim = checked_limits(memory_limit_mb, time_limit, weight);
  const rp::State s = checked_state(row, "state");
  rp::Result r;
  {
    nb::gil_scoped_release release;
    r = rp::solve(self.p, goal->g, s, want_plan, lim);
  }
  return nb::make_tuple(r.cost, steps_list(r.plan), r.expanded, r.generated, r.bytes);
}

nb::ndarray<nb::numpy, int64_t, nb::ndim<2>> costs(const RestaurantPyProblem& self, I32Mat rows,
                                                   std::vector<const RestaurantPyGoal*> goals, int threads,
                                                   int64_t memory_limit_mb, double time_limit,
                                                   double weight) {
  if (threads < 1 || threads > 1024) throw std::invalid_argument("threads must be in [1, 1024]");
  const rp::Limits lim = checked_limits(memory_limit_mb, time_limit, weight);
  for (const RestaurantPyGoal* g : goals) check_goal_owner(self, g);
  const std::vector<rp::State> states = checked_rows(rows);
  const size_t N = states.size(), T = goals.size();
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
          const size_t q = next.fetch_add(1);
          if (q >= total) break;
          O[q] = rp::solve(self.p, goals[q % T]->g, states[q / T], false, lim).cost;
        }
      } catch (const std::exception& exc) {
        std::lock_guard<std::mutex> lock(mu);
        if (error.empty()) error = exc.what();
        next.store(total);
      }
    };
    const int nt = int(std::min<size_t>(size_t(threads), std::max<size_t>(total, 1)));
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

int64_t heuristic(const RestaurantPyProblem& self, std::vector<int32_t> row, const RestaurantPyGoal* goal) {
  check_goal_owner(self, goal);
  return rp::heuristic(self.p, goal->g, checked_state(row, "state"));
}

//! The heuristic of every (state, goal), (N, G) int64 (-1: a detected dead end); with
//! every_place, the least over the robot at every place of max(h, 0) (the state's own robot
//! place ignored): Python's lower_bounds and end_bounds, each in one call.
nb::ndarray<nb::numpy, int64_t, nb::ndim<2>> heuristics(const RestaurantPyProblem& self, I32Mat rows,
                                                        std::vector<const RestaurantPyGoal*> goals,
                                                        bool every_place) {
  for (const RestaurantPyGoal* g : goals) check_goal_owner(self, g);
  const std::vector<rp::State> states = checked_rows(rows);
  const size_t N = states.size(), T = goals.size();
  std::unique_ptr<int64_t[]> out(new int64_t[N * T > 0 ? N * T : 1]);
  int64_t* O = out.get();
  {
    nb::gil_scoped_release release;
    for (size_t i = 0; i < N; ++i)
      for (size_t j = 0; j < T; ++j) {
        if (!every_place) {
          O[i * T + j] = rp::heuristic(self.p, goals[j]->g, states[i]);
          continue;
        }
        int64_t best = INT64_MAX;
        rp::State s = states[i];
        for (int place = 0; place < rp::kPlaces && best > 0; ++place) {
          s.robot = int8_t(place);
          best = std::min(best, std::max<int64_t>(rp::heuristic(self.p, goals[j]->g, s), 0));
        }
        O[i * T + j] = best;
      }
  }
  int64_t* data = out.release();
  nb::capsule owner(data, [](void* q) noexcept { delete[] static_cast<int64_t*>(q); });
  return nb::ndarray<nb::numpy, int64_t, nb::ndim<2>>(data, {N, T}, owner);
}

}  // namespace antplan_restaurant_binding

using namespace antplan_restaurant_binding;

NB_MODULE(_restaurant, m) {
  m.doc() = "antplan restaurant exact planner: A* over (move + action) macro steps (C++17).";
  m.def("abi_version", []() { return kAbiVersion; }, "Version of this module's Python ABI.");
  m.attr("DEFAULT_MEMORY_LIMIT_MB") = kDefaultMemoryLimitMb;
  m.attr("MEMORY_LIMIT") = rp::kMemoryLimit;
  m.attr("TIME_LIMIT") = rp::kTimeLimit;
  m.attr("ROW_WIDTH") = rp::kRowWidth;

  nb::class_<RestaurantPyGoal>(m, "Goal", "A goal compiled for one Problem (create with Problem.goal).")
      .def_prop_ro("candidates", [](const RestaurantPyGoal& g) { return int(g.g.candidates); });

  nb::class_<RestaurantPyProblem>(m, "Problem", "One environment's move costs (validated on creation).")
      .def(
          "__init__",
          [](RestaurantPyProblem* self, I64Mat cost) {
            if (cost.shape(0) != size_t(rp::kPlaces) || cost.shape(1) != size_t(rp::kPlaces))
              throw std::invalid_argument("move cost matrix must be 14 x 14");
            new (self) RestaurantPyProblem{rp::Problem(cost.data())};
          },
          "cost"_a)
      .def("goal", &make_goal, "at"_a, "hand_free"_a, "water"_a, "coffee"_a, "empty"_a,
           "clean"_a, "dirty"_a, "clear"_a, "sandwich"_a, "fruit"_a, "machine"_a,
           nb::keep_alive<0, 1>(),
           "Compile a goal: per object its goal container (-1 = none), object masks, the\n"
           "container mask to clear, the transients and the tank (-1 any, 0 dry, 1 water).")
      .def("solve", &solve, "state"_a, "goal"_a, "want_plan"_a = true,
           "memory_limit_mb"_a = kDefaultMemoryLimitMb, "time_limit"_a = 0.0, "weight"_a = 1.0,
           "Optimal plan (weight 1; else a weighted A*'s, cost at most weight x optimal):\n"
           "(cost, [(op, a, b, c), ...], expanded, generated, peak bytes); cost\n"
           "-1 if unsolvable, -2 (MEMORY_LIMIT) if the search would need more than\n"
           "memory_limit_mb, -3 (TIME_LIMIT) after time_limit seconds (0: none). state: 20\n"
           "integers (where[12], robot, held, dirty, water, coffee, machine_water, sandwich,\n"
           "fruit).")
      .def("costs", &costs, "states"_a, "goals"_a, "threads"_a = 1,
           "memory_limit_mb"_a = kDefaultMemoryLimitMb, "time_limit"_a = 0.0, "weight"_a = 1.0,
           "Optimal costs (weight 1; else a weighted A*'s) (states, goals) int64 (-1 unsolvable, -2 memory limit, -3 time\n"
           "limit; each search has its own limits); the GIL is released and the work is\n"
           "split over `threads` threads.")
      .def("heuristics", &heuristics, "states"_a, "goals"_a, "every_place"_a = false,
           "The heuristic of every (state, goal), (N, G) int64 (-1: a detected dead end); with\n"
           "every_place, the least over the robot at every place of max(h, 0).")
      .def("heuristic", &heuristic, "state"_a, "goal"_a,
           "The search's admissible estimate of a state (-1: a detected dead end).");
}
