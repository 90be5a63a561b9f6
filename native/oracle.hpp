// Preparation's hill-climbing on the exact V_AP in one native call (see oracle.cpp).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include "planner.hpp"

namespace antplan {

//! A task of the distribution turned out unsolvable from some state (index into the tasks).
struct unsolvable_task : std::runtime_error {
  int task;
  explicit unsolvable_task(int t)
      : std::runtime_error("task " + std::to_string(t) + " is unsolvable"), task(t) {}
};

//! A state along a plan where preparation may stop (after a macro step: hand empty), with the
//! plan's cost, primitive action count and macro steps so far (core/domain.py's Waypoint).
struct Waypoint {
  std::vector<int32_t> blocks;
  int robot;
  int64_t cost;
  int n_actions;
  int macros;
};

//! The waypoints of a valid macro plan from a valid state (Env.waypoints of its expansion).
std::vector<Waypoint> waypoints(const Problem& p, std::vector<int32_t> blocks, int robot,
                                int held, const std::vector<Macro>& plan);

//! One move of the climb: at round `round` the robot follows task `task`'s plan for its first
//! macro steps `plan` (cost `cost`, `n_actions` primitive actions) to the waypoint it keeps.
struct Move {
  int round, task;
  int64_t cost;
  int n_actions;
  std::vector<Macro> plan;
};

struct ClimbResult {
  double initial = 0;
  std::vector<double> trace;  // the current value after every round
  std::vector<Move> moves;
  std::vector<int32_t> blocks;
  int robot = 0, held = -1;
};

//! The oracle's decision for one task (anticipation/planners.py, Anticipatory with the exact
//! V_AP and Alg. 1's candidates): the myopic plan, G_tau, and the argmin of plan cost + weight x
//! V_AP(end state) over G_tau, ties to the myopic end state.
struct Decision {
  Result plan;                       // the myopic plan (cost -1: unsolvable)
  std::vector<int32_t> end_blocks;   // where it ends
  int end_robot = 0, end_held = -1;
  int total = 0;                     // |G_tau| (the myopic end state included)
  bool capped = false;               // G_tau reached the limit: not decided here
  int chosen = 0;                    // index into G_tau
  double estimate = 0, myopic_estimate = 0;  // exact V_AP of the chosen and the myopic end
  int64_t cost = 0;                  // the chosen plan's cost
  std::vector<Macro> macros;         // the chosen plan (the myopic one when chosen = 0)
  std::vector<int32_t> blocks;       // where it ends
  int robot = 0;
};

//! The exact V_AP of one environment's task distribution (goals with probabilities), with the
//! task costs of every state it has scored.
struct Oracle {
  const Problem* problem;
  std::vector<const CompiledGoal*> goals;
  std::vector<double> probs;
  int64_t max_nodes;
  size_t memo_states;
  std::unordered_map<std::string, std::vector<int64_t>> memo;

  //! Optimal cost of every task from a valid state (memoised); throws unsolvable_task.
  const std::vector<int64_t>& task_costs(const std::vector<int32_t>& blocks, int robot, int held);
  //! sum_j probs[j] * costs[j] in task order (anticipation/cost.py::expected_cost).
  double weighted(const std::vector<int64_t>& costs) const;
  //! The same sum over the tasks' admissible lower bounds: never above the V_AP.
  double bound(const std::vector<int32_t>& blocks, int robot, int held) const;
  //! The oracle's decision from a valid state (see Decision); `target[b]` is block b's task
  //! region or -1, `limit` the cap on G_tau.
  Decision decide(const std::vector<int32_t>& blocks, int robot, int held,
                  const CompiledGoal& goal, const int32_t* target, int limit, double weight);
  //! _climb_exact from a valid state over the rounds' tasks `drawn`.
  ClimbResult climb(std::vector<int32_t> blocks, int robot, int held,
                    const std::vector<int32_t>& drawn);
};

}  // namespace antplan
