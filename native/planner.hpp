// antplan native exact planner: data structures shared by the search and the Python binding.
// See planner.cpp (top comment) and docs/native-planner.md for the optimality argument.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace antplan {

//! Largest number of locations (bit masks are 64-bit; places = locations + start <= 64).
constexpr int kMaxLocations = 63;
//! Largest move / pick-place cost accepted (plans stay far below int64 overflow).
constexpr int64_t kMaxCost = int64_t(1) << 40;

//! One environment, compiled once: metric move costs between places (locations 0..L-1, start L),
//! the region of every location, region capacities and per-location distance bounds.
struct Problem {
  int L = 0;              // number of locations; place L is the robot's start
  int P = 0;              // places = L + 1
  int n_blocks = 0;       // blocks of every state of this environment
  int n_regions = 0;
  int64_t pick_place = 0; // cost of one pick and of one place
  std::vector<int64_t> d;              // P * P move costs
  std::vector<int32_t> region;         // region of each location
  std::vector<uint64_t> region_mask;   // locations of each region (bit mask)
  std::vector<int> capacity;           // locations per region
  std::vector<int64_t> nn;             // nn[l] = min over locations m != l of d(m, l)
  std::vector<int64_t> dout;           // dout[R * L + l] = min over locations m outside R of d(l, m)

  //! Validates everything (throws std::invalid_argument with a message naming the fault).
  Problem(const int64_t* cost, int places, const int32_t* loc_region, int n_regions, int n_blocks,
          int64_t pick_place);
  int64_t dist(int a, int b) const { return d[size_t(a) * P + b]; }
};

//! A goal compiled against a Problem: per goal block its target set of locations.
//! region[b] / loc[b] (per block, -1 = none) come from ("in-region", b, R) / ("at", b, l) atoms.
struct CompiledGoal {
  int k = 0;                          // goal blocks
  std::vector<int> block;             // their block indices
  std::vector<int> goal_index;        // per block: index into the goal blocks, or -1
  std::vector<uint64_t> target;       // per goal block: target locations (mask)
  std::vector<int> exact;             // per goal block: the exact location or -1
  std::vector<int64_t> dT;            // k * L: min over targets t of d(l, t)
  std::vector<int64_t> dTT;           // k * k: min over targets of i and of j of d(t_i, t_j)
  bool hand_empty = false;
  // Regions that receive goal blocks.
  std::vector<int> regions;           // region ids
  std::vector<uint64_t> reg_mask;     // their locations
  std::vector<uint64_t> exact_mask;   // exact goal locations inside them
  std::vector<int> room;              // capacity - goal blocks assigned to the region
  std::vector<int64_t> out_cost;      // per goal region and location: nn[l] + dout[R, l]
  uint64_t exact_all = 0;             // all exact goal locations
  std::vector<int> exact_list;        // goal indices with an exact location

  CompiledGoal(const Problem& p, const int32_t* region, const int32_t* loc, int n, bool hand_empty);
};

//! One macro step: pick the block at location `from` and place it at `to` (from = -1: place the
//! block held in the initial state).
using Macro = std::pair<int8_t, int8_t>;

struct Result {
  int64_t cost = -1;  // -1: unsolvable, -2: node limit exceeded
  std::vector<Macro> macros;
  int64_t expanded = 0;
  int64_t generated = 0;
};

//! Checks a state against a problem; returns an empty string if valid, else the reason.
std::string check_state(const Problem& p, const int32_t* blocks, int n, int robot, int held);

//! Optimal plan (or cost only) from the state to the goal. The state must be valid (check_state).
Result solve(const Problem& p, const CompiledGoal& g, const int32_t* blocks, int robot, int held,
             bool want_plan, int64_t max_nodes);

//! An admissible lower bound of the optimal cost from a valid state to the goal: the search's
//! heuristic at the state (0 if a block is held). Cheap: no search.
int64_t lower_bound(const Problem& p, const CompiledGoal& g, const int32_t* blocks, int robot,
                    int held);

//! Where a macro plan ends from a state (blocks, robot, held updated in place), and the blocks it
//! picks ordered by their last placement (goals.manipulated_blocks of the expanded plan).
//! Throws std::invalid_argument if a macro picks from an empty location or places on a full one.
std::vector<int> macro_end(const Problem& p, std::vector<int32_t>& blocks, int& robot, int& held,
                           const std::vector<Macro>& macros);

//! Alg. 1's G_tau (goals.alternate_goal_states) below its cap: the plan's end state first, then
//! every injective placement of the `moving` blocks onto the locations the other blocks of
//! `start` leave free (block b restricted to region target[b] unless -1), lexicographic, the end
//! state's own placement skipped. `rows` holds the first `keep` candidates, n_blocks locations
//! then the robot place each; `capped` says the placements reached `limit` (the caller samples).
struct Candidates {
  std::vector<int32_t> rows;
  int total = 0;
  bool capped = false;
};
Candidates alternate_goal_states(const Problem& p, const int32_t* start, const int32_t* end,
                                 int end_robot, const std::vector<int>& moving,
                                 const int32_t* target, int limit, int keep);

}  // namespace antplan
