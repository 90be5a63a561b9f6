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
constexpr int8_t kGone = 14;  // where[] inside the search of an object never touched again

// Object and container indices (model.py).
enum Obj { BOWL, MUG1, MUG2, CUP1, CUP2, JAR1, JAR2, SPREAD, KNIFE, GRINDS, BREAD, APPLE };
enum Con { FOUNTAIN, COFFEE_MACHINE, COUNTERTOP, DISHWASHER = 9 };
constexpr unsigned kWashable = 1u << BOWL | 1u << MUG1 | 1u << MUG2 | 1u << CUP1 | 1u << CUP2 |
                               1u << KNIFE;
constexpr unsigned kJars = 1u << JAR1 | 1u << JAR2;
constexpr unsigned kFillable = 1u << MUG1 | 1u << MUG2 | 1u << CUP1 | 1u << CUP2 | kJars;
constexpr unsigned kDrinkware = kFillable & ~kJars;
constexpr unsigned kAllObjects = (1u << kObjects) - 1;

// Primitive action codes (a step is {op, a, b, c}).
enum Op { MOVE, PICK, PLACE, FILL, REFILL, POUR, DRAIN, MAKE_COFFEE, WASH, SPREAD_ON, FRUIT_BOWL };

struct State {
  std::array<int8_t, kObjects> where{};  // container, -1 while held (kGone inside the search)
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

//! One object's relaxed costs over its 896 local states (restaurant.cpp): `cost` of its
//! remaining own actions; `stay`: whether its local goal is reachable without ever carrying it
//! away from the container it stands on; `free`: how many of its places, washes and
//! make-coffees beyond its last place the one-object cost may already pay for. `packed` holds
//! all three in one word per state (what the search reads): cost | stay << 56 | free << 57.
struct LocalTable {
  std::vector<int64_t> cost;
  std::vector<uint8_t> stay, free;
  std::vector<int64_t> packed;
};
constexpr int64_t kPackedInf = int64_t(1) << 55;  // a packed cost at least this: unreachable
constexpr int64_t kCostMask = (int64_t(1) << 56) - 1;
constexpr int kMaxFree = 63;  // more free sources than arrivals (at most 12) change nothing
struct TableCache;

struct Problem {
  int64_t d[kPlaces][kPlaces];
  int64_t enter[kContainers];             // least move cost into each container
  int64_t other[kContainers];             // least cost of an unknown arrival source (.cpp)
  std::shared_ptr<TableCache> cache;      // local tables by local goal (restaurant.cpp)
  explicit Problem(const int64_t* cost);  // validates (std::invalid_argument)
};

//! A goal compiled against a Problem: action-family switches, the objects that may matter,
//! and per object a table of relaxed costs (see restaurant.cpp).
struct CompiledGoal {
  GoalSpec spec;
  bool allow_fill = false, allow_coffee = false, allow_spread = false, allow_fruit = false;
  bool need_machine_water = false;
  uint16_t candidates = 0;    // objects with a possible role in the goal
  uint16_t coffee_ok = 0;     // drinkware whose goal atoms allow it to end with coffee
  uint16_t end_ok[kObjects] = {};  // containers each object may end on
  int64_t near_open[kContainers] = {};  // least d(Y, X) over other Y an unplaced object may end on
  bool impossible = false;    // no state satisfies the goal
  // tables[o][v]: object o's relaxed costs (v: the grinds' variant, see restaurant.cpp)
  std::shared_ptr<const LocalTable> tables[kObjects][2];
  const int64_t* raw[kObjects][2] = {};  // LocalTable::packed
  CompiledGoal(const Problem& p, const GoalSpec& spec);
  //! The packed word of object o's local state (LocalTable::packed).
  int64_t table(int o, int v, int local) const { return raw[o][v][local]; }
};

struct Step {
  int8_t op, a, b, c;
};

//! Why a search stopped without an answer.
constexpr int64_t kUnsolvable = -1, kMemoryLimit = -2, kTimeLimit = -3;

//! The resources one search may use: bytes of its own tables, and seconds (0: no limit).
struct Limits {
  int64_t max_bytes = int64_t(2) << 30;
  double max_seconds = 0.0;
  //! f = g + weight x h: 1 is A* (optimal); above 1 a weighted A*, whose plans cost at most
  //! weight x the optimum (satisficing, the follow-up's myopic planner's kind).
  double weight = 1.0;
};

struct Result {
  int64_t cost = kUnsolvable;  // or kMemoryLimit / kTimeLimit
  std::vector<Step> plan;
  int64_t expanded = 0, generated = 0, bytes = 0;
};

//! Empty if the row is a valid state, else what is wrong.
std::string check_row(const int32_t* row);
State from_row(const int32_t* row);
bool satisfies(const CompiledGoal& g, const State& s);
Result solve(const Problem& p, const CompiledGoal& g, const State& s, bool want_plan,
             const Limits& limits);
//! The heuristic value of a state (for tests: admissibility); -1 for a detected dead end.
int64_t heuristic(const Problem& p, const CompiledGoal& g, const State& s);

}  // namespace antplan::restaurant
