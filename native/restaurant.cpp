// The restaurant's exact planner: A* over macro steps "(move to container C if needed) + one
// non-move action at C", with an admissible heuristic and provably safe pruning.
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
//  * an object that is not held, in no goal atom, not on a container the goal wants clear and
//    has no role in an allowed recipe (a jar when fill/refill is allowed; any fillable when the
//    tank must get water; any cup/mug under machine-dry; the grinds when make-coffee is allowed;
//    the ingredients and the knife of an allowed recipe) is never touched: its own actions change
//    only its own facts, and the tank (pour: more water, which is read only when make-coffee is
//    allowed, and then every fillable is kept; make-coffee of it: a drier tank, kept when
//    machine-dry is asked); while it would be held only hand-independent actions can run.
//
// Heuristic h(s) = sum over kept objects o of T_o(local state of o)
//                + 150 * P + acquisitions + 100 * recipes + approach.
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
// All terms count disjoint parts of the plan's cost, so h is admissible; h = -1 marks states from
// which a local goal is unreachable (e.g. coffee never leaves a cup) or the tank cannot be dried.
// h need not be consistent: a node whose g improves is reopened.
#include "restaurant.hpp"

#include <algorithm>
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
constexpr int32_t kTabInf = std::numeric_limits<int32_t>::max();
constexpr int kLocal = kPlaces * 2 * 8 * 4;  // 896 local states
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

std::shared_ptr<const Table> build_table(const Problem& p, int o, const LocalGoal& g) {
  // Reverse edges in one flat array (CSR by target): the tables are built on the Python
  // thread that compiles a goal, so this is latency the caller sees.
  struct Edge {
    int from, to;
    int64_t c;
  };
  std::vector<Edge> edges;
  edges.reserve(kLocal * 16);
  std::vector<int64_t> dist(kLocal, kInf);
  using QE = std::pair<int64_t, int>;
  std::vector<QE> heap;
  for (int pos = 0; pos < kPlaces; ++pos)
    for (int held = 0; held < 2; ++held) {
      if (pos == kStart && !held) continue;
      for (int bits = 0; bits < 32; ++bits) {
        const int d = bits >> 4 & 1, w = bits >> 3 & 1, k = bits >> 2 & 1, s = bits >> 1 & 1,
                  f = bits & 1;
        const int u = local_index(pos, held, d, w, k, s, f);
        local_successors(p, o, g, pos, held, d, w, k, s, f,
                         [&](int v, int64_t c) { edges.push_back(Edge{u, v, c}); });
        if (local_goal_met(g, pos, held, d, w, k, s, f)) {
          dist[size_t(u)] = 0;
          heap.emplace_back(0, u);
        }
      }
    }
  std::vector<int> start(kLocal + 1, 0);
  for (const Edge& e : edges) ++start[size_t(e.to) + 1];
  for (int i = 0; i < kLocal; ++i) start[size_t(i) + 1] += start[size_t(i)];
  std::vector<std::pair<int, int64_t>> rev(edges.size());
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (const Edge& e : edges) rev[size_t(fill[size_t(e.to)]++)] = {e.from, e.c};
  }
  std::priority_queue<QE, std::vector<QE>, std::greater<QE>> q(std::greater<QE>(),
                                                                std::move(heap));
  while (!q.empty()) {
    const auto [du, u] = q.top();
    q.pop();
    if (du > dist[size_t(u)]) continue;
    for (int i = start[size_t(u)]; i < start[size_t(u) + 1]; ++i) {
      const auto [v, c] = rev[size_t(i)];
      if (du + c < dist[size_t(v)]) {
        dist[size_t(v)] = du + c;
        q.emplace(du + c, v);
      }
    }
  }
  auto t = std::make_shared<Table>(kLocal);
  for (int i = 0; i < kLocal; ++i)
    (*t)[size_t(i)] = dist[size_t(i)] >= kTabInf ? kTabInf : int32_t(dist[size_t(i)]);
  return t;
}

}  // namespace

// Tables are shared by every goal of a problem with the same local goal (exact state goals share
// most of them).
struct TableCache {
  std::mutex mu;
  std::map<uint64_t, std::shared_ptr<const Table>> tables;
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
}

namespace {
std::shared_ptr<const Table> table_for(const Problem& p, int o, const LocalGoal& g) {
  const uint64_t key = g.key(o);
  std::lock_guard<std::mutex> lock(p.cache->mu);
  auto it = p.cache->tables.find(key);
  if (it != p.cache->tables.end()) return it->second;
  auto t = build_table(p, o, g);
  p.cache->tables.emplace(key, t);
  return t;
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
  for (int o = 0; o < kObjects; ++o) {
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
    g.fill = allow_fill;
    g.coffee = allow_coffee;
    g.spread = allow_spread;
    g.fruit = allow_fruit;
    if (g.want_d == 2 || g.want_w == 2 || g.want_k == 2) impossible = true;
    if (g.at >= 0 && has(sp.clear, g.at)) impossible = true;
    if (impossible) continue;
    for (int v = 0; v < (o == GRINDS ? 2 : 1); ++v) {
      g.want_cm = v == 1;
      tables[o][v] = table_for(p, o, g);
      raw[o][v] = tables[o][v]->data();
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
    for (int o = 0; o < kObjects; ++o)
      if (s.where[size_t(o)] >= 0 && has(g.clear, s.where[size_t(o)])) return false;
  return g.machine < 0 || (g.machine == 1) == s.machine_water;
}

namespace {

struct Search {
  const Problem& p;
  const CompiledGoal& g;
  unsigned keep;  // objects the search may touch

  Search(const Problem& p_, const CompiledGoal& g_, const State& s0) : p(p_), g(g_) {
    unsigned k = g.candidates;
    if (s0.held >= 0) k |= 1u << s0.held;
    for (int o = 0; o < kObjects; ++o)
      if (s0.where[size_t(o)] >= 0 && has(g.spec.clear, s0.where[size_t(o)])) k |= 1u << o;
    keep = k;
  }

  //! h(s) (top comment) or -1 for a dead end.
  int64_t h(const State& s) const {
    if (g.impossible) return -1;
    const GoalSpec& sp = g.spec;
    const unsigned dw_need = (sp.coffee & ~s.coffee) | (sp.dirty & kDrinkware & ~s.dirty);
    int m = popcount(dw_need);
    if (sp.machine == 0 && s.machine_water && m == 0) {
      if (!(g.coffee_ok & keep & ~s.coffee)) return -1;
      m = 1;
    }
    const int v = g.allow_coffee && m > 0 ? 1 : 0;
    int64_t sum = 0;
    for (unsigned rest = keep; rest; rest &= rest - 1) {
      const int o = __builtin_ctz(rest);
      const int w = s.where[size_t(o)];
      const int held = w < 0;
      const int pos = held ? s.robot : w;
      const int k = o == GRINDS ? 0 : has(s.coffee, o);
      const int t = int(g.table(o, o == GRINDS ? v : 0,
                                 local_index(pos, held, has(s.dirty, o), has(s.water, o), k,
                                             s.sandwich, s.fruit)));
      if (t == kTabInf) return -1;
      sum += t;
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
    if (s.held < 0 && !satisfies(g, s)) {
      int64_t best = kInf;
      for (unsigned rest = keep; rest; rest &= rest - 1) {
        const int o = __builtin_ctz(rest);
        best = std::min(best, p.d[s.robot][s.where[size_t(o)]]);
      }
      if (best >= kInf) return -1;
      sum += best;
    }
    return sum;
  }

  //! Calls out(container, step, action cost, successor) for every macro step from s.
  template <class F>
  void successors(const State& s, F&& out) const {
    const int h = s.held;
    const unsigned kept = keep;
    for (int c = 0; c < kContainers; ++c) {
      auto emit = [&](Op op, int a, int b, int cc, int64_t cost, const State& t) {
        out(c, Step{int8_t(op), int8_t(a), int8_t(b), int8_t(cc)}, cost, t);
      };
      if (h < 0) {
        for (unsigned rest = kept; rest; rest &= rest - 1) {
          const int o = __builtin_ctz(rest);
          if (s.where[size_t(o)] != c) continue;
          State t = s;
          t.where[size_t(o)] = -1;
          t.held = int8_t(o);
          t.robot = int8_t(c);
          emit(PICK, o, c, 0, kPick, t);
        }
      } else {
        State t = s;
        t.where[size_t(h)] = int8_t(c);
        t.held = -1;
        t.robot = int8_t(c);
        emit(PLACE, h, c, 0, kPlace, t);
        held_actions(s, c, emit);
      }
      if (c == DISHWASHER)
        for (unsigned rest = kept & kWashable & s.dirty; rest; rest &= rest - 1) {
          const int o = __builtin_ctz(rest);
          if (s.where[size_t(o)] != c) continue;
          State t = s;
          t.dirty = uint16_t(t.dirty & ~(1u << o));
          t.robot = int8_t(c);
          emit(WASH, o, 0, 0, kWash, t);
        }
      if (c == COFFEE_MACHINE && g.allow_coffee && s.machine_water &&
          s.where[GRINDS] == COFFEE_MACHINE)
        for (unsigned rest = kept & kDrinkware & ~s.dirty & ~s.water & ~s.coffee; rest;
             rest &= rest - 1) {
          const int o = __builtin_ctz(rest);
          if (s.where[size_t(o)] != c) continue;
          State t = s;
          t.coffee = uint16_t(t.coffee | 1u << o);
          t.dirty = uint16_t(t.dirty | 1u << o);
          t.machine_water = false;
          t.robot = int8_t(c);
          emit(MAKE_COFFEE, o, 0, 0, kCoffee, t);
        }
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
      for (unsigned rest = keep & kJars & s.water; rest; rest &= rest - 1) {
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
};

struct Entry {
  int64_t f, g;
  int32_t node;
  bool operator<(const Entry& o) const { return f != o.f ? f > o.f : g < o.g; }
};

class NodeTable {
 public:
  NodeTable() : slots_(512, -1) {}
  //! The node index stored for key, or -1; with insert, stores `fresh` where absent.
  int32_t find(const std::vector<Node>& nodes, const Key& k, int32_t fresh) {
    if (size_t(count_ + 1) * 2 > slots_.size()) grow(nodes);
    size_t i = mix(k.a ^ mix(k.b)) & (slots_.size() - 1);
    while (slots_[i] >= 0) {
      if (nodes[size_t(slots_[i])].key == k) return slots_[i];
      i = (i + 1) & (slots_.size() - 1);
    }
    if (fresh >= 0) slots_[i] = fresh, ++count_;
    return -1;
  }

 private:
  void grow(const std::vector<Node>& nodes) {
    std::vector<int32_t> old(slots_.size() * 2, -1);
    old.swap(slots_);
    for (int32_t n : old) {
      if (n < 0) continue;
      const Key& k = nodes[size_t(n)].key;
      size_t i = mix(k.a ^ mix(k.b)) & (slots_.size() - 1);
      while (slots_[i] >= 0) i = (i + 1) & (slots_.size() - 1);
      slots_[i] = n;
    }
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

}  // namespace

int64_t heuristic(const Problem& p, const CompiledGoal& g, const State& s) {
  return Search(p, g, s).h(s);
}

Result solve(const Problem& p, const CompiledGoal& g, const State& s0, bool want_plan,
             int64_t max_nodes) {
  Result r;
  const Search search(p, g, s0);
  const int64_t h0 = search.h(s0);
  if (h0 < 0) return r;
  std::vector<Node> nodes;
  nodes.reserve(256);
  NodeTable table;
  std::priority_queue<Entry> open;
  nodes.push_back(Node{pack(s0), 0, h0, -1, s0.robot, Step{0, 0, 0, 0}});
  table.find(nodes, nodes[0].key, 0);
  open.push(Entry{h0, 0, 0});
  while (!open.empty()) {
    const Entry e = open.top();
    open.pop();
    if (e.g > nodes[size_t(e.node)].g) continue;  // stale entry
    const State s = unpack(nodes[size_t(e.node)].key);
    if (satisfies(g, s)) {
      r.cost = e.g;
      if (want_plan) r.plan = extract(nodes, e.node);
      return r;
    }
    if (++r.expanded > max_nodes) {
      r.cost = -2;
      return r;
    }
    const int32_t parent = e.node;
    search.successors(s, [&](int c, Step step, int64_t cost, const State& t) {
      const int64_t g2 = e.g + (c == s.robot ? 0 : p.d[s.robot][c]) + cost;
      const Key k = pack(t);
      const int32_t fresh = int32_t(nodes.size());
      const int32_t old = table.find(nodes, k, -1);
      ++r.generated;
      if (old >= 0) {
        Node& n = nodes[size_t(old)];
        if (g2 >= n.g) return;
        n.g = g2, n.parent = parent, n.from = s.robot, n.step = step;
        open.push(Entry{g2 + n.h, g2, old});
        return;
      }
      const int64_t h2 = search.h(t);
      if (h2 < 0) return;
      nodes.push_back(Node{k, g2, h2, parent, s.robot, step});
      table.find(nodes, k, fresh);
      open.push(Entry{g2 + h2, g2, fresh});
    });
  }
  return r;  // exhausted: unsolvable
}

}  // namespace antplan::restaurant
