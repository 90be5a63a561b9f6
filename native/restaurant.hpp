// antplan native exact planner for the restaurant domain (module antplan._restaurant).
// The action semantics are the shared spec's action table (Env.apply in
// src/antplan/domains/restaurant/world.py); restaurant.cpp explains the search and the
// admissibility of its heuristic.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace antplan::restaurant {

constexpr int kContainers = 13;
constexpr int kPlaces = 14;
constexpr int kStart = 13;
constexpr int kObjects = 12;
constexpr int kRowWidth = 20;  // a state row: where[12], robot, held, dirty, water, coffee,
                               // machine_water, sandwich, fruit
constexpr int64_t kMaxMoveCost = int64_t(1) << 32;

// Object and container indices (model.py).
enum Obj { BOWL, MUG1, MUG2, CUP1, CUP2, JAR1, JAR2, SPREAD, KNIFE, GRINDS, BREAD, APPLE };
enum Con { FOUNTAIN, COFFEE_MACHINE, COUNTERTOP, DISHWASHER = 9 };
constexpr unsigned kWashable = 1u << BOWL | 1u << MUG1 | 1u << MUG2 | 1u << CUP1 | 1u << CUP2 |
                               1u << KNIFE;
constexpr unsigned kJars = 1u << JAR1 | 1u << JAR2;
constexpr unsigned kFillable = 1u << MUG1 | 1u << MUG2 | 1u << CUP1 | 1u << CUP2 | kJars;
constexpr unsigned kDrinkware = kFillable & ~kJars;

// Primitive action codes (a step is {op, a, b, c}).
enum Op { MOVE, PICK, PLACE, FILL, REFILL, POUR, DRAIN, MAKE_COFFEE, WASH, SPREAD_ON, FRUIT_BOWL };

struct State {
  std::array<int8_t, kObjects> where{};  // container, -1 while held
  int8_t robot = kStart;
  int8_t held = -1;
  uint16_t dirty = 0, water = 0, coffee = 0;
  bool machine_water = false, sandwich = false, fruit = false;
};

//! The goal atoms resolved to indices and masks (GoalSpec of world.py).
struct GoalSpec {
  std::array<int8_t, kObjects> at{};  // goal container per object or -1
  bool hand_free = false;
  uint16_t water = 0, coffee = 0, empty = 0, clean = 0, dirty = 0;
  uint16_t clear = 0;  // container mask
  bool sandwich = false, fruit = false;
  int machine = -1;  // -1 any, 0 dry, 1 water
};

using Table = std::vector<int32_t>;
struct TableCache;

struct Problem {
  int64_t d[kPlaces][kPlaces];
  std::shared_ptr<TableCache> cache;      // local tables by local goal (restaurant.cpp)
  explicit Problem(const int64_t* cost);  // validates (std::invalid_argument)
};

//! A goal compiled against a Problem: action-family switches, the objects that may matter,
//! and per object a table of relaxed costs (see restaurant.cpp).
struct CompiledGoal {
  GoalSpec spec;
  bool allow_fill = false, allow_coffee = false, allow_spread = false, allow_fruit = false;
  bool need_machine_water = false;
  uint16_t candidates = 0;    // objects relevant whatever the start state
  uint16_t coffee_ok = 0;     // drinkware whose goal atoms allow it to end with coffee
  bool impossible = false;    // no state satisfies the goal
  // tables[o][v][local]: relaxed cost of object o's remaining own actions (v: grinds variant)
  std::shared_ptr<const Table> tables[kObjects][2];
  const int32_t* raw[kObjects][2] = {};
  CompiledGoal(const Problem& p, const GoalSpec& spec);
  int32_t table(int o, int v, int local) const { return raw[o][v][local]; }
};

struct Step {
  int8_t op, a, b, c;
};

struct Result {
  int64_t cost = -1;  // -1 unsolvable, -2 node limit
  std::vector<Step> plan;
  int64_t expanded = 0, generated = 0;
};

//! Empty if the row is a valid state, else what is wrong.
std::string check_row(const int32_t* row);
State from_row(const int32_t* row);
bool satisfies(const CompiledGoal& g, const State& s);
Result solve(const Problem& p, const CompiledGoal& g, const State& s, bool want_plan,
             int64_t max_nodes);
//! The heuristic value of a state (for tests: admissibility); -1 for a detected dead end.
int64_t heuristic(const Problem& p, const CompiledGoal& g, const State& s);

}  // namespace antplan::restaurant
