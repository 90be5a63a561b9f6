// The restaurant's exact planner: A* over macro steps "(move to container C if needed) + one
// non-move action at C", with an admissible heuristic and provably safe pruning, bounded by
// the memory and time it may use (Limits), never by a node count.
//
// Macro steps. Every non-move action needs the robot at one container; goals never mention the
// robot and move costs are metric-closed, so consecutive moves of an optimal plan merge into one
// (or vanish) and trailing moves vanish: some optimal plan alternates at most one move with one
// non-move action. The search therefore branches over (container, action) pairs.
//
// Pruning (each rule keeps some optimal plan; the argument is a dominance: drop the pruned
// actions from any plan, and also every later pour/drain of an object that no longer holds water
// and every wash of an object that is no longer dirty; the rest stays applicable and ends in a
// state that satisfies the goal, because water, coffee and dirt only ever shrink and the tank is
// at least as dry, while positions, the hand and the transients are unchanged):
//  * fill/refill only add water: pruned unless the goal has has-water, has-coffee,
//    machine-water or dirty(cup/mug) (the tank is read only by make-coffee, whose loss then
//    only removes coffee and dirt that no atom wants);
//  * make-coffee only adds coffee and dirt and dries the tank: pruned unless the goal has
//    has-coffee, dirty(cup/mug) or machine-dry;
//  * apply-spread / make-fruit-bowl only add the transient and dirt: pruned unless the goal has
//    spread-applied (resp. in-bowl or dirty(bowl1)) or dirty(knife1);
//  * a *free* object (in no goal atom and with no role in an allowed recipe: a jar when
//    fill/refill is allowed; any fillable when the tank must get water; any cup/mug under
//    machine-dry; the grinds when make-coffee is allowed; the ingredients and the knife of an
//    allowed recipe) has no action but pick and place, and is picked only from a container the
//    goal wants clear. Its other actions change only its own facts and the tank (pour: more
//    water, read only when make-coffee is allowed, and then every fillable has a role;
//    make-coffee of it: a drier tank, and under machine-dry every cup/mug has a role). Drop
//    every pick of it from a container the goal does not want clear, together with everything
//    it does until its next place: in between the robot held it, so only moves and
//    hand-independent actions ran, and they still do; it now stays where it was, which the goal
//    allows (the first such pick is from its start, or from where an earlier kept place left it
//    on a container not wanted clear). So once a free object stands on a container not wanted
//    clear it is never touched again: the search marks it kGone and forgets where it is.
//  * a free object picked from the only container the goal wants clear is not placed back
//    there: drop that pick and place (as above, it stays where it was). The object held at the
//    start is exempt (it was not picked by the plan).
//  * free objects on the same container are interchangeable (renaming two of them maps plans to
//    plans of the same cost that meet the goal: only their own facts differ, and no goal atom or
//    allowed action reads them), so of those only the lowest-indexed one is picked.
//
// Heuristic h(s) = sum over kept objects o of T_o(local state of o)
//                + 150 * P + acquisitions + 100 * recipes + max(approach, entries).
// Kept objects: the objects with a role, the held one, and the free ones on a container the goal
// wants clear; the others never move in the pruned search, which still holds an optimal plan
// from every state, so a bound on its cheapest plan is a bound on the optimal cost.
//  * T_o: the exact cost, by a backward Dijkstra over the 896 local states (position, held,
//    dirty, water, coffee, sandwich, fruit) of o alone, of o's own remaining actions with moves
//    free except while o is held (carry moves cost d). Every real action is charged to one
//    owner object (pick/place/fill/refill/pour/drain/wash/make-coffee of O: O; the recipes:
//    nobody), and the robot holds one object at a time, so the projections of a real plan onto
//    the objects are relaxed plans whose carry moves are disjoint parts of the real travel. In T_o
//    fill/refill cost 0, pour costs 50 (like drain) and recipe steps cost 0; the difference is
//    charged below. Local goals are o's goal atoms (plus "not held" under hand-free, "somewhere
//    else" for clear, "at the coffee machine once" for the grinds while coffee is still needed).
//  * P = max(0, m + [machine-water goal] - [tank has water]) pours are needed, m = cups/mugs that
//    still need a make-coffee (has-coffee or dirty unmet; one make-coffee each); each pour costs
//    200 = 50 (in T_o) + 150.
//  * acquisitions: A = |has-water unmet| + max(0, P - (fillables holding water now)) fills or
//    refills (every pour empties its carrier); each costs >= 50, and the first is a fill (1000)
//    if no jar holds water.
//  * recipes: max(#needed among {spread, fruit bowl}, [knife must get dirty]) times 100.
//  * approach: with the hand free and the goal unmet, the first non-move action acts on a kept
//    object where it stands, reached by empty-handed travel: min over them of d(robot, .).
//  * entries: empty-handed arrivals. A *departure* from container X is the robot leaving X
//    holding an object that stood on X during that visit (a maximal stay at X); a visit has at
//    most one, since the robot holds one object. Let L_X be the kept objects on X that must
//    depart (their local goal is unreachable without a carry move away from X: LocalTable.stay).
//    A visit to X is the current one (I_X = [robot at X]), or begins with an empty-handed
//    arrival (E_X of them) or a carried one; a carried arrival's visit can have a departure only
//    after placing the object it brought, and if that object then leaves again, that is one more
//    departure to serve. Counting departures against visits, E_X >= e_X = L_X - I_X - A_X - B_X,
//    where A_X counts the kept objects not on X now that may end on X (their goal container, or
//    any container not wanted clear when the goal does not place them) and B_X the objects of
//    L_X that may end on X (they leave and come back).
//    What each such arrival costs: merge consecutive moves (moves are metric, so the plan gets
//    no dearer), and an empty-handed move follows a place, a wash or a make-coffee (every other
//    action leaves the hand full), or starts the plan with the hand free; it costs the distance
//    from where that action happened, and distinct moves follow distinct actions. So the e_X
//    arrivals at X cost at least the e_X cheapest of these sources, each used once: the start
//    (robot's place, hand free), and every place, wash and make-coffee of the plan. Known
//    sources: the last place of each kept object that must move (T_o > 0): at its goal
//    container, or for one the goal does not place, at a container it may end on (the nearest
//    to X). Any other source costs the plan more, beyond the one-object costs: let U_o be the
//    least, over o's relaxed plans, of their cost - 200 per place - 200 per wash - 50 per
//    make-coffee, + 200 (a Dijkstra that subtracts those amounts; LocalTable.free). The
//    projection of the plan onto o costs at least U_o - 200 + 200 p + 200 w + 50 k (p places, w
//    washes, k make-coffees), and h counts T_o of it; so o's places, washes and make-coffees,
//    but for a set of them worth A_o = T_o - U_o + 200 (its last place among them, when it
//    must move), are paid by the projection's excess over T_o, which no other term of h counts.
//    Beyond the last place that is at most ceil((A_o - 200) / 200) more, + 1 for the one
//    make-coffee a cup or mug can have (coffee never leaves it), or ceil(A_o / 200) (+ 1) when
//    o need not move: LocalTable.free of them, taken as sources at enter[X] = min over places
//    Y != X of d(Y, X) (an arrival at X comes from elsewhere). Every other source costs at
//    least min(enter[X] + 200, d(DW, X) + 200, d(CM, X) + 50). An object that needs nothing
//    but to move, or to be filled or drained on the way, has none free (U_o >= T_o).
//    Arrivals at different containers are different moves (and taking each container's
//    cheapest sources on its own, sharing them, only lowers the sum), and no empty-handed move
//    is in any T_o: entries = sum over X of those costs, and the empty-handed travel is at least
//    max(approach, entries) (the approach may be one of those arrivals).
// All terms count disjoint parts of the plan's cost, so h is admissible; h = -1 marks states from
// which a local goal is unreachable (e.g. coffee never leaves a cup) or the tank cannot be dried.
// h need not be consistent: a node whose g improves is reopened.
//
// Lazy estimates. A generated node is queued with h minus its entries term (admissible too:
// Search::h_first); when it first reaches the top of the open list it gets the full h and, if
// that raised its f, is queued again. A* stays optimal (every queued f is a lower bound), and
// most generated nodes never reach the top, so few pay for the entries count.
//
// Limits. The search stops with kMemoryLimit before its node store, open list and hash table
// together would exceed Limits::max_bytes (counting a growing array's old and new copies), and
// with kTimeLimit after Limits::max_seconds (checked every 256 expansions); costs are int64
// throughout (move costs up to 2^32, so no sum of a plan's costs can overflow).
#include "restaurant.hpp"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <queue>
#include <stdexcept>
#include <utility>

namespace antplan::restaurant {
namespace {

constexpr int64_t kInf = std::numeric_limits<int64_t>::max() / 4;
constexpr int kLocal = kPlaces * 2 * 8 * 4;  // 896 local states
constexpr int kPerPlace = kLocal / kPlaces;  // local states per position
constexpr int64_t kPick = 100, kPlace = 100, kFill = 1000, kRefill = 50, kPour = 200,
                  kDrain = 50, kCoffee = 50, kWash = 200, kRecipe = 100;

inline bool has(unsigned mask, int o) { return mask >> o & 1u; }
inline int popcount(unsigned x) { return __builtin_popcount(x); }

// -- local (one-object) relaxation -----------------------------------------------------------
struct LocalGoal {
  int at = -1;
  bool hand_free = false;
  int want_d = -1, want_w = -1, want_k = -1;
  bool want_s = false, want_f = false, want_cm = false;
  unsigned not_at = 0;
  bool fill = false, coffee = false, spread = false, fruit = false;

  uint64_t key(int o) const {
    uint64_t k = uint64_t(o);
    k = k << 5 | uint64_t(at + 1);
    k = k << 1 | hand_free;
    k = k << 2 | uint64_t(want_d + 1);
    k = k << 2 | uint64_t(want_w + 1);
    k = k << 2 | uint64_t(want_k + 1);
    k = k << 3 | (want_s | want_f << 1 | want_cm << 2);
    k = k << 13 | not_at;
    k = k << 4 | (fill | coffee << 1 | spread << 2 | fruit << 3);
    return k;
  }
};

inline int local_index(int pos, int held, int d, int w, int k, int s, int f) {
  return ((pos * 2 + held) * 8 + (d * 4 + w * 2 + k)) * 4 + s * 2 + f;
}

bool local_goal_met(const LocalGoal& g, int pos, int held, int d, int w, int k, int s, int f) {
  if (g.hand_free && held) return false;
  if (g.at >= 0 && (held || pos != g.at)) return false;
  if (!held && has(g.not_at, pos)) return false;
  if (g.want_d >= 0 && d != g.want_d) return false;
  if (g.want_w >= 0 && w != g.want_w) return false;
  if (g.want_k >= 0 && k != g.want_k) return false;
  if (g.want_s && !s) return false;
  if (g.want_f && !f) return false;
  if (g.want_cm && !k) return false;
  return true;
}

//! The local successors of one local state of object o (see the top comment).
template <class F>
void local_successors(const Problem& p, int o, const LocalGoal& g, int pos, int held, int d,
                      int w, int k, int s, int f, F&& out) {
  auto to = [&](int pos2, int h2, int d2, int w2, int k2, int s2, int f2, int64_t c) {
    out(local_index(pos2, h2, d2, w2, k2, s2, f2), c);
  };
  if (!held) {
    if (pos >= kContainers) return;  // never: nothing stands at the start pose
    to(pos, 1, d, w, k, s, f, kPick);
    if (pos == DISHWASHER && d && has(kWashable, o)) to(pos, 0, 0, w, k, s, f, kWash);
    if (pos == COFFEE_MACHINE && g.coffee && has(kDrinkware, o) && !d && !w && !k)
      to(pos, 0, 1, w, 1, s, f, kCoffee);
    if (pos == COFFEE_MACHINE && g.want_cm && !k) to(pos, 0, d, w, 1, s, f, 0);
    if (pos == COUNTERTOP) {
      if (o == BOWL && g.fruit && !d) to(pos, 0, 1, w, k, s, 1, 0);
      if (o == APPLE && g.fruit) to(pos, 0, d, w, k, s, 1, 0);
      if ((o == BREAD || o == SPREAD) && g.spread && !s) to(pos, 0, d, w, k, 1, f, 0);
    }
    return;
  }
  for (int c = 0; c < kContainers; ++c)
    if (c != pos) to(c, 1, d, w, k, s, f, p.d[pos][c]);
  if (pos >= kContainers) return;  // held at the start pose: only carrying away
  to(pos, 0, d, w, k, s, f, kPlace);
  if (g.fill && has(kFillable, o) && !d && !w && !k) to(pos, 1, d, 1, k, s, f, 0);
  if (w && (pos == FOUNTAIN || pos == COFFEE_MACHINE)) to(pos, 1, d, 0, k, s, f, kDrain);
  if (o == KNIFE && pos == COUNTERTOP && !d) {
    if (g.spread && !s) to(pos, 1, 1, w, k, 1, f, 0);
    if (g.fruit) to(pos, 1, 1, w, k, s, 1, 0);
  }
}

struct LocalEdge {
  int from, to;
  int64_t c;
};

//! The flag bits (d w k s f, as in local_index) that o's local state can have or need: the
//! others never change along o's local edges and are 0 in o's valid states, except the
//! sandwich and fruit transients, which the table just repeats.
unsigned live_bits(int o) {
  unsigned b = 0;
  if (has(kWashable, o)) b |= 16;
  if (has(kFillable, o)) b |= 8;
  if (has(kDrinkware, o) || o == GRINDS) b |= 4;
  if (o == BREAD || o == SPREAD || o == KNIFE) b |= 2;
  if (o == APPLE || o == BOWL || o == KNIFE) b |= 1;
  return b;
}

//! Every local edge among the states whose dead bits (live_bits) are 0, and the goal states
//! among them as the Dijkstra's sources.
std::vector<LocalEdge> local_edges(const Problem& p, int o, const LocalGoal& g,
                                   std::vector<int>& goals) {
  std::vector<LocalEdge> edges;
  edges.reserve(kLocal * 16);
  const unsigned dead = 31u & ~live_bits(o);
  for (int pos = 0; pos < kPlaces; ++pos)
    for (int held = 0; held < 2; ++held) {
      if (pos == kStart && !held) continue;
      for (int bits = 0; bits < 32; ++bits) {
        if (bits & dead) continue;
        const int d = bits >> 4 & 1, w = bits >> 3 & 1, k = bits >> 2 & 1, s = bits >> 1 & 1,
                  f = bits & 1;
        const int u = local_index(pos, held, d, w, k, s, f);
        local_successors(p, o, g, pos, held, d, w, k, s, f,
                         [&](int v, int64_t c) { edges.push_back(LocalEdge{u, v, c}); });
        if (local_goal_met(g, pos, held, d, w, k, s, f)) goals.push_back(u);
      }
    }
  return edges;
}

using Reverse = std::vector<std::pair<int, int64_t>>;  // (from, cost) by target (CSR)

//! Backward Dijkstra over the local edges: each state's least `init(goal) + sum of
//! cost(from, to, c)` over paths to a goal state.
template <class Init, class Cost>
std::vector<int64_t> backward(const std::vector<int>& start, const Reverse& rev,
                              const std::vector<int>& goals, Init init, Cost cost) {
  std::vector<int64_t> dist(kLocal, kInf);
  using QE = std::pair<int64_t, int>;
  std::vector<QE> heap;
  heap.reserve(rev.size() + goals.size());
  std::priority_queue<QE, std::vector<QE>, std::greater<QE>> q(std::greater<QE>(),
                                                                std::move(heap));
  for (int u : goals) {
    dist[size_t(u)] = std::min(dist[size_t(u)], init(u));
    q.emplace(dist[size_t(u)], u);
  }
  while (!q.empty()) {
    const auto [du, u] = q.top();
    q.pop();
    if (du > dist[size_t(u)]) continue;
    for (int i = start[size_t(u)]; i < start[size_t(u) + 1]; ++i) {
      const auto [v, c] = rev[size_t(i)];
      const int64_t dv = du + cost(v, u, c);
      if (dv < dist[size_t(v)]) {
        dist[size_t(v)] = dv;
        q.emplace(dv, v);
      }
    }
  }
  return dist;
}

inline int64_t held_of(int local) { return local >> 5 & 1; }

//! Fills the local states with dead bits set (local_edges) from the same state without them.
void repeat_dead_bits(LocalTable& t, int o) {
  const int dead = int(31u & ~live_bits(o));
  if (!dead) return;
  for (int v = 0; v < kLocal; ++v) {
    if (!(v & dead)) continue;
    const int u = v & ~dead;  // the flag bits are local_index's lowest five
    t.cost[size_t(v)] = t.cost[size_t(u)];
    t.stay[size_t(v)] = t.stay[size_t(u)];
    t.free[size_t(v)] = t.free[size_t(u)];
  }
}

std::shared_ptr<const LocalTable> build_table(const Problem& p, int o, const LocalGoal& g) {
  // Reverse edges in one flat array (CSR by target): the tables are built on the Python
  // thread that compiles a goal, so this is latency the caller sees.
  std::vector<int> goals;
  const std::vector<LocalEdge> edges = local_edges(p, o, g, goals);
  std::vector<int> start(kLocal + 1, 0);
  for (const LocalEdge& e : edges) ++start[size_t(e.to) + 1];
  for (int i = 0; i < kLocal; ++i) start[size_t(i) + 1] += start[size_t(i)];
  Reverse rev(edges.size());
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (const LocalEdge& e : edges) rev[size_t(fill[size_t(e.to)]++)] = {e.from, e.c};
  }
  auto t = std::make_shared<LocalTable>();
  t->cost = backward(start, rev, goals, [](int) { return int64_t(0); },
                     [](int, int, int64_t c) { return c; });
  // paid: U = 200 + min over plans of (cost - 200 x places - 200 x washes - 50 x coffees),
  // by Dijkstra on the reduced costs c' + phi(from) - phi(to) >= 0, where c' is c - 200 for a
  // place, c - c = 0 for a wash or make-coffee (the only costly steps of a placed object), and
  // phi = 100 while held: pick and place both reduce to 0, only the steps while held keep their
  // cost, and U(v) = 200 + R(v) - phi(v).
  const std::vector<int64_t> reduced = backward(
      start, rev, goals, [](int u) { return 100 * held_of(u); },
      [](int v, int u, int64_t c) { return held_of(v) && held_of(u) ? c : 0; });
  t->free.assign(kLocal, 0);
  for (int v = 0; v < kLocal; ++v) {
    const int64_t tv = t->cost[size_t(v)], uv = 200 + reduced[size_t(v)] - 100 * held_of(v);
    if (tv >= kInf || reduced[size_t(v)] >= kInf) continue;
    const int64_t rest = tv - uv + (tv > 0 ? 0 : 200);  // allowance beyond the last place
    if (rest > 0)
      t->free[size_t(v)] = uint8_t(std::min<int64_t>(kMaxFree, (rest + 199) / 200 + has(kDrinkware, o)));
  }
  // stay: the goal reachable by edges that keep the position (no carry move).
  t->stay.assign(kLocal, 0);
  std::vector<int> stack(goals);
  for (int u : goals) t->stay[size_t(u)] = 1;
  while (!stack.empty()) {
    const int u = stack.back();
    stack.pop_back();
    for (int i = start[size_t(u)]; i < start[size_t(u) + 1]; ++i) {
      const int v = rev[size_t(i)].first;
      if (v / kPerPlace == u / kPerPlace && !t->stay[size_t(v)]) {
        t->stay[size_t(v)] = 1;
        stack.push_back(v);
      }
    }
  }
  repeat_dead_bits(*t, o);
  t->packed.resize(kLocal);
  for (int v = 0; v < kLocal; ++v) {
    const int64_t c = std::min(t->cost[size_t(v)], kPackedInf);
    const int64_t f = std::min<int64_t>(t->free[size_t(v)], kMaxFree);
    t->packed[size_t(v)] = c | int64_t(t->stay[size_t(v)]) << 56 | f << 57;
  }
  return t;
}

}  // namespace

// Tables are shared by every goal of a problem with the same local goal (exact state goals share
// most of them).
struct TableCache {
  std::mutex mu;
  std::map<uint64_t, std::shared_ptr<const LocalTable>> tables;
};

// -- problem and goal ---------------------------------------------------------------------------
Problem::Problem(const int64_t* cost) : cache(std::make_shared<TableCache>()) {
  for (int a = 0; a < kPlaces; ++a)
    for (int b = 0; b < kPlaces; ++b) {
      const int64_t c = cost[a * kPlaces + b];
      if (c < 0 || c > kMaxMoveCost)
        throw std::invalid_argument("move cost out of range [0, 2^32]");
      if ((a == b) != (c == 0))
        throw std::invalid_argument("move costs must be zero exactly on the diagonal");
      d[a][b] = c;
    }
  for (int a = 0; a < kPlaces; ++a)
    for (int b = 0; b < kPlaces; ++b) {
      if (d[a][b] != d[b][a]) throw std::invalid_argument("move costs must be symmetric");
      for (int c = 0; c < kPlaces; ++c)
        if (d[a][c] > d[a][b] + d[b][c])
          throw std::invalid_argument("move costs must be metric (triangle inequality)");
    }
  for (int x = 0; x < kContainers; ++x) {
    enter[x] = kInf;
    for (int y = 0; y < kPlaces; ++y)
      if (y != x) enter[x] = std::min(enter[x], d[y][x]);
    // the least an unknown source of an empty-handed arrival at x costs (restaurant.cpp)
    other[x] = enter[x] + kPlace + kPick;
    if (x != DISHWASHER) other[x] = std::min(other[x], d[DISHWASHER][x] + kWash);
    if (x != COFFEE_MACHINE) other[x] = std::min(other[x], d[COFFEE_MACHINE][x] + kCoffee);
  }
}

namespace {
std::shared_ptr<const LocalTable> table_for(const Problem& p, int o, const LocalGoal& g) {
  const uint64_t key = g.key(o);
  std::lock_guard<std::mutex> lock(p.cache->mu);
  auto it = p.cache->tables.find(key);
  if (it != p.cache->tables.end()) return it->second;
  auto t = build_table(p, o, g);
  p.cache->tables.emplace(key, t);
  return t;
}

//! Object o's local goal under the goal spec (the top comment's "local goals").
LocalGoal local_goal(const CompiledGoal& cg, int o) {
  const GoalSpec& sp = cg.spec;
  LocalGoal g;
  g.at = sp.at[size_t(o)];
  g.hand_free = sp.hand_free;
  if (has(sp.clean, o)) g.want_d = 0;
  if (has(sp.dirty, o)) g.want_d = has(sp.clean, o) ? 2 : 1;  // 2: never met
  if (has(sp.water, o)) g.want_w = 1;
  if (has(sp.coffee, o)) g.want_k = 1;
  if (has(sp.empty, o)) {
    g.want_w = g.want_w == 1 ? 2 : 0;
    g.want_k = g.want_k == 1 ? 2 : 0;
  }
  g.want_s = sp.sandwich && (o == BREAD || o == SPREAD || o == KNIFE);
  g.want_f = sp.fruit && (o == APPLE || o == BOWL || o == KNIFE);
  g.not_at = sp.clear;
  g.fill = cg.allow_fill;
  g.coffee = cg.allow_coffee;
  g.spread = cg.allow_spread;
  g.fruit = cg.allow_fruit;
  return g;
}
}  // namespace

CompiledGoal::CompiledGoal(const Problem& p, const GoalSpec& sp) : spec(sp) {
  const unsigned mentioned = sp.water | sp.coffee | sp.empty | sp.clean | sp.dirty;
  unsigned at_mask = 0;
  for (int o = 0; o < kObjects; ++o)
    if (sp.at[size_t(o)] >= 0) at_mask |= 1u << o;
  need_machine_water = sp.coffee || sp.machine == 1 || (sp.dirty & kDrinkware);
  allow_fill = sp.water || need_machine_water;
  allow_coffee = sp.coffee || (sp.dirty & kDrinkware) || sp.machine == 0;
  allow_spread = sp.sandwich || has(sp.dirty, KNIFE);
  allow_fruit = sp.fruit || has(sp.dirty, KNIFE) || has(sp.dirty, BOWL);
  unsigned c = mentioned | at_mask;
  if (allow_fill) c |= kJars;
  if (need_machine_water) c |= kFillable;
  if (sp.machine == 0) c |= kDrinkware;
  if (allow_coffee) c |= 1u << GRINDS;
  if (allow_spread) c |= 1u << BREAD | 1u << SPREAD | 1u << KNIFE;
  if (allow_fruit) c |= 1u << APPLE | 1u << BOWL | 1u << KNIFE;
  candidates = uint16_t(c);
  coffee_ok = uint16_t(kDrinkware & ~sp.empty & ~sp.water);
  const unsigned open_end = ((1u << kContainers) - 1) & ~unsigned(sp.clear);
  for (int x = 0; x < kContainers; ++x) {
    near_open[x] = std::numeric_limits<int64_t>::max() / 4;
    for (int y = 0; y < kContainers; ++y)
      if (y != x && has(open_end, y)) near_open[x] = std::min(near_open[x], p.d[y][x]);
  }
  for (int o = 0; o < kObjects; ++o) {
    const int at = sp.at[size_t(o)];
    end_ok[o] = uint16_t(at >= 0 ? 1u << at : open_end);
    LocalGoal g = local_goal(*this, o);
    if (g.want_d == 2 || g.want_w == 2 || g.want_k == 2) impossible = true;
    if (g.at >= 0 && has(sp.clear, g.at)) impossible = true;
    if (impossible) continue;
    for (int v = 0; v < (o == GRINDS ? 2 : 1); ++v) {
      g.want_cm = v == 1;
      tables[o][v] = table_for(p, o, g);
      raw[o][v] = tables[o][v]->packed.data();
    }
  }
}

// -- states -----------------------------------------------------------------------------------
std::string check_row(const int32_t* r) {
  int held = -1, n_held = 0;
  for (int o = 0; o < kObjects; ++o) {
    if (r[o] < -1 || r[o] >= kContainers)
      return "where[" + std::to_string(o) + "] = " + std::to_string(r[o]) +
             ": expected a container index or -1";
    if (r[o] == -1) held = o, ++n_held;
  }
  if (r[12] < 0 || r[12] >= kPlaces) return "robot: expected a place index 0-13";
  if (n_held > 1 || r[13] != held) return "held does not match the objects with no place";
  const int32_t full = (1 << kObjects) - 1;
  if (r[14] < 0 || r[14] > full || (r[14] & ~int32_t(kWashable))) return "dirty: bad mask";
  if (r[15] < 0 || r[15] > full || (r[15] & ~int32_t(kFillable))) return "water: bad mask";
  if (r[16] < 0 || r[16] > full || (r[16] & ~int32_t(kDrinkware))) return "coffee: bad mask";
  if (r[15] & r[16]) return "water/coffee: an object holds both";
  for (int i = 17; i < 20; ++i)
    if (r[i] != 0 && r[i] != 1) return "flags must be 0 or 1";
  return "";
}

State from_row(const int32_t* r) {
  State s;
  for (int o = 0; o < kObjects; ++o) s.where[size_t(o)] = int8_t(r[o]);
  s.robot = int8_t(r[12]);
  s.held = int8_t(r[13]);
  s.dirty = uint16_t(r[14]);
  s.water = uint16_t(r[15]);
  s.coffee = uint16_t(r[16]);
  s.machine_water = r[17] != 0;
  s.sandwich = r[18] != 0;
  s.fruit = r[19] != 0;
  return s;
}

bool satisfies(const CompiledGoal& cg, const State& s) {
  const GoalSpec& g = cg.spec;
  if (cg.impossible) return false;
  if (g.hand_free && s.held >= 0) return false;
  for (int o = 0; o < kObjects; ++o)
    if (g.at[size_t(o)] >= 0 && s.where[size_t(o)] != g.at[size_t(o)]) return false;
  if ((g.water & ~s.water) || (g.coffee & ~s.coffee) || (g.dirty & ~s.dirty)) return false;
  if ((g.empty & (s.water | s.coffee)) || (g.clean & s.dirty)) return false;
  if ((g.sandwich && !s.sandwich) || (g.fruit && !s.fruit)) return false;
  if (g.clear)
    for (int o = 0; o < kObjects; ++o) {
      const int w = s.where[size_t(o)];
      if (w >= 0 && w < kContainers && has(g.clear, w)) return false;
    }
  return g.machine < 0 || (g.machine == 1) == s.machine_water;
}

namespace {

struct Search {
  const Problem& p;
  const CompiledGoal& g;
  unsigned free_;          // objects with no role (top comment)
  int start_free = -1;     // the free object held at the start, if any
  int only_clear = -1;     // the container the goal wants clear, if it is just one

  Search(const Problem& p_, const CompiledGoal& g_, const State& s0) : p(p_), g(g_) {
    free_ = kAllObjects & ~unsigned(g.candidates);
    if (s0.held >= 0 && has(free_, s0.held)) start_free = s0.held;
    if (popcount(g.spec.clear) == 1) only_clear = __builtin_ctz(g.spec.clear);
  }

  bool on_clear(int w) const { return w >= 0 && w < kContainers && has(g.spec.clear, w); }

  //! The objects the search may touch in s: those with a role, the held one, and the free
  //! ones on a container the goal wants clear.
  unsigned keep(const State& s) const {
    unsigned k = g.candidates;
    if (s.held >= 0) k |= 1u << s.held;
    if (g.spec.clear)
      for (unsigned rest = free_ & ~k; rest; rest &= rest - 1) {
        const int o = __builtin_ctz(rest);
        if (on_clear(s.where[size_t(o)])) k |= 1u << o;
      }
    return k;
  }

  //! The state with every free object off the wanted-clear containers marked kGone.
  State canonical(State s) const {
    for (unsigned rest = free_; rest; rest &= rest - 1) {
      const int o = __builtin_ctz(rest);
      const int w = s.where[size_t(o)];
      if (w >= 0 && !on_clear(w)) s.where[size_t(o)] = kGone;
    }
    return s;
  }

  //! The empty-handed arrivals' bound of the top comment ("entries"): `moving`, the kept
  //! objects that must move (their last place is a known source), and `unpaid` sources that
  //! cost no more than their distance.
  int64_t entries(const State& s, unsigned keep_mask, unsigned depart, unsigned moving,
                  int unpaid) const {
    int leave[kContainers] = {};
    unsigned places = 0;
    for (unsigned rest = depart; rest; rest &= rest - 1) {
      const int w = s.where[size_t(__builtin_ctz(rest))];
      ++leave[w];
      places |= 1u << w;
    }
    int64_t total = 0;
    for (; places; places &= places - 1) {
      const int x = __builtin_ctz(places);
      int n = leave[x] - (s.robot == x);
      for (unsigned rest = keep_mask; rest && n > 0; rest &= rest - 1) {
        const int o = __builtin_ctz(rest);
        if (has(g.end_ok[o], x) && (s.where[size_t(o)] != x || has(depart, o))) --n;
      }
      if (n > 0) total += arrivals(s, x, n, moving, unpaid);
    }
    return total;
  }

  //! The least cost of n empty-handed arrivals at x (top comment).
  int64_t arrivals(const State& s, int x, int n, unsigned moving, int unpaid) const {
    const int64_t other = p.other[x];
    int64_t total = std::min(n, unpaid) * p.enter[x];  // the cheapest any source can be
    n -= std::min(n, unpaid);
    if (n == 0) return total;
    int64_t cost[kObjects + 1];
    int k = 0;
    if (s.held < 0 && s.robot != x) cost[k++] = p.d[s.robot][x];
    for (unsigned rest = moving; rest; rest &= rest - 1) {
      const int o = __builtin_ctz(rest), at = g.spec.at[size_t(o)];
      const int64_t c = at >= 0 ? (at == x ? kInf : p.d[at][x]) : g.near_open[x];
      if (c < other) cost[k++] = c;
    }
    if (n == 1) return total + (k ? *std::min_element(cost, cost + k) : other);
    std::sort(cost, cost + k);
    for (int i = 0; i < n; ++i) total += i < k ? cost[i] : other;
    return total;
  }

  //! h(s) (top comment) or -1 for a dead end.
  int64_t h(const State& s) const { return estimate<true>(s); }
  //! h(s) without the entries term: cheaper, also admissible (the search's first estimate).
  int64_t h_first(const State& s) const { return estimate<false>(s); }

  template <bool Full>
  int64_t estimate(const State& s) const {
    if (g.impossible) return -1;
    const GoalSpec& sp = g.spec;
    const unsigned dw_need = (sp.coffee & ~s.coffee) | (sp.dirty & kDrinkware & ~s.dirty);
    const unsigned kept = keep(s);
    int m = popcount(dw_need);
    if (sp.machine == 0 && s.machine_water && m == 0) {
      if (!(g.coffee_ok & kept & ~s.coffee)) return -1;
      m = 1;
    }
    const int v = g.allow_coffee && m > 0 ? 1 : 0;
    int64_t sum = 0;
    unsigned depart = 0, moving = 0;
    int unpaid = 0;
    for (unsigned rest = kept; rest; rest &= rest - 1) {
      const int o = __builtin_ctz(rest);
      const int w = s.where[size_t(o)];
      const int held = w < 0;
      const int pos = held ? s.robot : w;
      const int k = o == GRINDS ? 0 : has(s.coffee, o);
      const int vo = o == GRINDS ? v : 0;
      const int local =
          local_index(pos, held, has(s.dirty, o), has(s.water, o), k, s.sandwich, s.fruit);
      const int64_t packed = g.table(o, vo, local), t = packed & kCostMask;
      if (t >= kPackedInf) return -1;
      sum += t;
      if (!Full) continue;
      if (!held && !(packed >> 56 & 1)) depart |= 1u << o;
      if (t > 0) moving |= 1u << o;
      unpaid += int(packed >> 57);
    }
    const int pours = std::max(0, m + (sp.machine == 1) - int(s.machine_water));
    sum += 150 * int64_t(pours);
    const int acq = popcount(sp.water & ~s.water) +
                    std::max(0, pours - popcount(s.water & kFillable));
    if (acq > 0) sum += kRefill * acq + ((s.water & kJars) ? 0 : kFill - kRefill);
    const int need_s = sp.sandwich && !s.sandwich;
    const int need_f = (sp.fruit && !s.fruit) || (has(sp.dirty, BOWL) && !has(s.dirty, BOWL));
    const int need_k = has(sp.dirty, KNIFE) && !has(s.dirty, KNIFE);
    sum += kRecipe * std::max(need_s + need_f, need_k);
    int64_t approach = 0;
    if (s.held < 0 && !satisfies(g, s)) {
      approach = kInf;
      for (unsigned rest = kept; rest; rest &= rest - 1)
        approach = std::min(approach, p.d[s.robot][s.where[size_t(__builtin_ctz(rest))]]);
      if (approach >= kInf) return -1;
    }
    if (!Full || !depart) return sum + approach;
    return sum + std::max(approach, entries(s, kept, depart, moving, unpaid));
  }

  //! Calls out(container, step, action cost, successor) for every macro step from s.
  template <class F>
  void successors(const State& s, F&& out) const {
    const int h = s.held;
    const unsigned kept = keep(s);
    const unsigned roles = g.candidates;
    for (int c = 0; c < kContainers; ++c) {
      auto emit = [&](Op op, int a, int b, int cc, int64_t cost, const State& t) {
        out(c, Step{int8_t(op), int8_t(a), int8_t(b), int8_t(cc)}, cost, t);
      };
      if (h < 0) {
        unsigned here = 0;
        for (unsigned rest = kept; rest; rest &= rest - 1) {
          const int o = __builtin_ctz(rest);
          if (s.where[size_t(o)] == c) here |= 1u << o;
        }
        if (here & free_) here = (here & roles) | (here & free_ & (0u - (here & free_)));
        for (; here; here &= here - 1) {
          const int o = __builtin_ctz(here);
          State t = s;
          t.where[size_t(o)] = -1;
          t.held = int8_t(o);
          t.robot = int8_t(c);
          emit(PICK, o, c, 0, kPick, t);
        }
      } else if (has(free_, h)) {
        if (c != only_clear || h == start_free) {
          State t = s;
          t.where[size_t(h)] = on_clear(c) ? int8_t(c) : kGone;
          t.held = -1;
          t.robot = int8_t(c);
          emit(PLACE, h, c, 0, kPlace, t);
        }
      } else {
        State t = s;
        t.where[size_t(h)] = int8_t(c);
        t.held = -1;
        t.robot = int8_t(c);
        emit(PLACE, h, c, 0, kPlace, t);
        held_actions(s, c, emit);
      }
      if (c == DISHWASHER) washes(s, roles, emit);
      if (c == COFFEE_MACHINE) coffees(s, roles, emit);
    }
  }

  template <class E>
  void washes(const State& s, unsigned roles, E& emit) const {
    for (unsigned rest = roles & kWashable & s.dirty; rest; rest &= rest - 1) {
      const int o = __builtin_ctz(rest);
      if (s.where[size_t(o)] != DISHWASHER) continue;
      State t = s;
      t.dirty = uint16_t(t.dirty & ~(1u << o));
      t.robot = int8_t(DISHWASHER);
      emit(WASH, o, 0, 0, kWash, t);
    }
  }

  template <class E>
  void coffees(const State& s, unsigned roles, E& emit) const {
    if (!g.allow_coffee || !s.machine_water || s.where[GRINDS] != COFFEE_MACHINE) return;
    for (unsigned rest = roles & kDrinkware & ~s.dirty & ~s.water & ~s.coffee; rest;
         rest &= rest - 1) {
      const int o = __builtin_ctz(rest);
      if (s.where[size_t(o)] != COFFEE_MACHINE) continue;
      State t = s;
      t.coffee = uint16_t(t.coffee | 1u << o);
      t.dirty = uint16_t(t.dirty | 1u << o);
      t.machine_water = false;
      t.robot = int8_t(COFFEE_MACHINE);
      emit(MAKE_COFFEE, o, 0, 0, kCoffee, t);
    }
  }

  template <class E>
  void held_actions(const State& s, int c, E& emit) const {
    const int h = s.held;
    State t = s;
    t.robot = int8_t(c);
    const bool fillable = has(kFillable, h) && !has(s.dirty | s.water | s.coffee, h);
    if (g.allow_fill && fillable) {
      t.water = uint16_t(s.water | 1u << h);
      if (c == FOUNTAIN) emit(FILL, h, 0, 0, kFill, t);
      for (unsigned rest = g.candidates & kJars & s.water; rest; rest &= rest - 1) {
        const int j = __builtin_ctz(rest);
        if (s.where[size_t(j)] == c) emit(REFILL, h, j, c, kRefill, t);
      }
      t.water = s.water;
    }
    if (has(s.water, h) && (c == FOUNTAIN || c == COFFEE_MACHINE)) {
      t.water = uint16_t(s.water & ~(1u << h));
      if (c == FOUNTAIN) emit(DRAIN, h, 0, 0, kDrain, t);
      if (c == COFFEE_MACHINE) {
        t.machine_water = true;
        emit(POUR, h, 0, 0, kPour, t);
        t.machine_water = s.machine_water;
      }
      t.water = s.water;
    }
    if (c == COUNTERTOP && h == KNIFE && !has(s.dirty, KNIFE)) {
      t.dirty = uint16_t(s.dirty | 1u << KNIFE);
      if (g.allow_spread && !s.sandwich && s.where[BREAD] == c && s.where[SPREAD] == c) {
        t.sandwich = true;
        emit(SPREAD_ON, BREAD, SPREAD, KNIFE, kRecipe, t);
        t.sandwich = s.sandwich;
      }
      if (g.allow_fruit && s.where[APPLE] == c && s.where[BOWL] == c && !has(s.dirty, BOWL)) {
        t.dirty = uint16_t(t.dirty | 1u << BOWL);
        t.fruit = true;
        emit(FRUIT_BOWL, APPLE, BOWL, KNIFE, kRecipe, t);
      }
    }
  }
};

// -- the A* search ------------------------------------------------------------------------------
struct Key {
  uint64_t a, b;
  bool operator==(const Key& o) const { return a == o.a && b == o.b; }
};

Key pack(const State& s) {
  uint64_t a = 0;
  for (int o = 0; o < kObjects; ++o) a |= uint64_t(s.where[size_t(o)] & 15) << (4 * o);
  a |= uint64_t(s.robot) << 48;
  const uint64_t b = uint64_t(s.dirty) | uint64_t(s.water) << 12 | uint64_t(s.coffee) << 24 |
                     uint64_t(s.machine_water) << 36 | uint64_t(s.sandwich) << 37 |
                     uint64_t(s.fruit) << 38;
  return {a, b};
}

State unpack(const Key& k) {
  State s;
  s.held = -1;
  for (int o = 0; o < kObjects; ++o) {
    const int w = int(k.a >> (4 * o) & 15);
    s.where[size_t(o)] = int8_t(w == 15 ? -1 : w);
    if (w == 15) s.held = int8_t(o);
  }
  s.robot = int8_t(k.a >> 48 & 15);
  s.dirty = uint16_t(k.b & 0xFFF);
  s.water = uint16_t(k.b >> 12 & 0xFFF);
  s.coffee = uint16_t(k.b >> 24 & 0xFFF);
  s.machine_water = k.b >> 36 & 1;
  s.sandwich = k.b >> 37 & 1;
  s.fruit = k.b >> 38 & 1;
  return s;
}

inline uint64_t mix(uint64_t x) {
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdULL;
  x ^= x >> 33;
  x *= 0xc4ceb9fe1a85ec53ULL;
  return x ^ (x >> 33);
}

struct Node {
  Key key;
  int64_t g, h;
  int32_t parent;
  int8_t from;  // robot place before the macro step
  Step step;
  bool full;  // h is the full estimate, not yet only Search::h_first
};

struct Entry {
  int64_t f, g;
  int32_t node;
};

// The open list's order: least f, then greatest g (deeper first), as a max-heap comparator
// (a type, so that the heap's calls inline).
struct Worse {
  bool operator()(const Entry& x, const Entry& y) const {
    return x.f != y.f ? x.f > y.f : x.g < y.g;
  }
};

//! The byte budget of one search: growing an array counts its old and new copies.
class Budget {
 public:
  explicit Budget(int64_t max_bytes) : max_(max_bytes) {}
  //! Whether an array of `old_bytes` may grow to `new_bytes`; if so, records it.
  bool grow(int64_t old_bytes, int64_t new_bytes) {
    if (used_ + new_bytes > max_) return false;
    used_ += new_bytes - old_bytes;
    peak_ = std::max(peak_, used_ + old_bytes);
    return true;
  }
  int64_t peak() const { return std::max(peak_, used_); }

 private:
  int64_t max_, used_ = 0, peak_ = 0;
};

//! Appends to v unless growing it would exceed the budget.
template <class T>
bool push(std::vector<T>& v, const T& x, Budget& budget) {
  if (v.size() == v.capacity()) {
    const size_t cap = std::max<size_t>(256, v.capacity() * 2);
    if (!budget.grow(int64_t(v.capacity() * sizeof(T)), int64_t(cap * sizeof(T)))) return false;
    v.reserve(cap);
  }
  v.push_back(x);
  return true;
}

class NodeTable {
 public:
  //! The node index stored for key, or -1; with fresh >= 0, stores it where absent.
  //! Returns -2 if the table would have to grow beyond the budget.
  int32_t find(const std::vector<Node>& nodes, const Key& k, int32_t fresh, Budget& budget) {
    if (size_t(count_ + 1) * 2 > slots_.size() && !grow(nodes, budget)) return -2;
    size_t i = mix(k.a ^ mix(k.b)) & (slots_.size() - 1);
    while (slots_[i] >= 0) {
      if (nodes[size_t(slots_[i])].key == k) return slots_[i];
      i = (i + 1) & (slots_.size() - 1);
    }
    if (fresh >= 0) slots_[i] = fresh, ++count_;
    return -1;
  }

 private:
  bool grow(const std::vector<Node>& nodes, Budget& budget) {
    const size_t n = std::max<size_t>(512, slots_.size() * 2);
    if (!budget.grow(int64_t(slots_.size() * 4), int64_t(n * 4))) return false;
    std::vector<int32_t> old(n, -1);
    old.swap(slots_);
    for (int32_t j : old) {
      if (j < 0) continue;
      const Key& k = nodes[size_t(j)].key;
      size_t i = mix(k.a ^ mix(k.b)) & (slots_.size() - 1);
      while (slots_[i] >= 0) i = (i + 1) & (slots_.size() - 1);
      slots_[i] = j;
    }
    return true;
  }
  std::vector<int32_t> slots_;
  int64_t count_ = 0;
};

std::vector<Step> extract(const std::vector<Node>& nodes, int32_t n) {
  std::vector<Step> rev;
  for (; nodes[size_t(n)].parent >= 0; n = nodes[size_t(n)].parent) {
    const Node& nd = nodes[size_t(n)];
    const int to = int(nd.key.a >> 48 & 15);
    rev.push_back(nd.step);
    if (nd.from != to) rev.push_back(Step{int8_t(MOVE), nd.from, int8_t(to), 0});
  }
  return {rev.rbegin(), rev.rend()};
}

//! The A* state of one solve: nodes, open list, hash table, budget and clock.
class AStar {
 public:
  AStar(const Problem& p, const Search& search, const Limits& limits)
      : p_(p), search_(search), limits_(limits), budget_(limits.max_bytes),
        t0_(std::chrono::steady_clock::now()) {}

  Result run(const CompiledGoal& g, const State& s0, bool want_plan) {
    Result r;
    const int64_t h0 = search_.h(s0);
    if (h0 < 0) return r;
    if (!add(pack(s0), 0, h0, -1, s0.robot, Step{0, 0, 0, 0})) return stop(r, kMemoryLimit);
    nodes_[0].full = true;
    while (!open_.empty()) {
      std::pop_heap(open_.begin(), open_.end(), Worse());
      const Entry e = open_.back();
      open_.pop_back();
      Node& n = nodes_[size_t(e.node)];
      if (e.g > n.g) continue;  // stale entry
      const State s = unpack(n.key);
      if (!n.full) {  // lazy: the full estimate only for nodes that reach the top
        n.full = true;
        const int64_t hf = search_.h(s);
        if (hf > n.h) {
          n.h = hf;
          if (!push_open(Entry{f(n.g, hf), n.g, e.node})) return stop(r, kMemoryLimit);
          continue;
        }
      }
      if (satisfies(g, s)) {
        r.cost = e.g;
        if (want_plan) r.plan = extract(nodes_, e.node);
        return stop(r, e.g);
      }
      if ((++r.expanded & 255) == 0 && out_of_time()) return stop(r, kTimeLimit);
      if (!expand(s, e, r)) return stop(r, kMemoryLimit);
    }
    return stop(r, kUnsolvable);
  }

 private:
  Result& stop(Result& r, int64_t cost) {
    r.cost = cost;
    r.bytes = budget_.peak();
    return r;
  }

  //! The open list's priority: g + h, or g + weight x h in a weighted A* (Limits::weight).
  int64_t f(int64_t g, int64_t h) const {
    return limits_.weight == 1.0 ? g + h : g + int64_t(limits_.weight * double(h));
  }

  bool out_of_time() const {
    if (limits_.max_seconds <= 0) return false;
    const std::chrono::duration<double> dt = std::chrono::steady_clock::now() - t0_;
    return dt.count() > limits_.max_seconds;
  }

  bool add(const Key& k, int64_t g, int64_t h, int32_t parent, int8_t from, Step step) {
    const int32_t fresh = int32_t(nodes_.size());
    if (!push(nodes_, Node{k, g, h, parent, from, step, false}, budget_)) return false;
    if (table_.find(nodes_, k, fresh, budget_) == -2) return false;
    return push_open(Entry{f(g, h), g, fresh});
  }

  bool push_open(const Entry& e) {
    if (!push(open_, e, budget_)) return false;
    std::push_heap(open_.begin(), open_.end(), Worse());
    return true;
  }

  //! Generates the successors of s; false when the budget is exhausted.
  bool expand(const State& s, const Entry& e, Result& r) {
    bool ok = true;
    search_.successors(s, [&](int c, Step step, int64_t cost, const State& t) {
      if (!ok) return;
      const int64_t g2 = e.g + (c == s.robot ? 0 : p_.d[s.robot][c]) + cost;
      const Key k = pack(t);
      ++r.generated;
      const int32_t old = table_.find(nodes_, k, -1, budget_);
      if (old == -2) {
        ok = false;
        return;
      }
      if (old >= 0) {
        Node& n = nodes_[size_t(old)];
        if (g2 >= n.g) return;
        n.g = g2, n.parent = e.node, n.from = s.robot, n.step = step;
        ok = push_open(Entry{f(g2, n.h), g2, old});
        return;
      }
      const int64_t h2 = search_.h_first(t);
      if (h2 >= 0) ok = add(k, g2, h2, e.node, s.robot, step);
    });
    return ok;
  }

  const Problem& p_;
  const Search& search_;
  const Limits& limits_;
  Budget budget_;
  std::chrono::steady_clock::time_point t0_;
  std::vector<Node> nodes_;
  std::vector<Entry> open_;
  NodeTable table_;
};

}  // namespace

int64_t heuristic(const Problem& p, const CompiledGoal& g, const State& s) {
  return Search(p, g, s).h(s);
}

Result solve(const Problem& p, const CompiledGoal& g, const State& s0, bool want_plan,
             const Limits& limits) {
  const Search search(p, g, s0);
  return AStar(p, search, limits).run(g, search.canonical(s0), want_plan);
}

}  // namespace antplan::restaurant
