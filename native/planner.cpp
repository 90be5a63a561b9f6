// antplan native exact planner: A* over pick-and-place macro steps.
//
// WHY THE MACRO SPACE LOSES NOTHING. A primitive plan is a word over move / pick / place. Between
// two consecutive grasp actions (pick or place) the robot only moves; by the triangle inequality
// of the metric move costs, any run of moves a -> ... -> b costs at least d(a, b), so it can be
// replaced by the single move a -> b (or by nothing when a = b) without raising the cost or
// changing any other fluent. Moves after the last grasp action are dropped. With one gripper
// the grasp actions alternate pick, place, pick, ... (starting with place when a block is held
// initially), so every plan is at least as expensive as one of the form
//   [move, place,] (move, pick, move, place)*  [move, pick]?
// A trailing pick only removes a block from a location; no goal atom (in-region / at /
// hand-empty) becomes true by it, so dropping it keeps the goal and lowers the cost. The same
// block picked and placed at the same location is a no-op and can be dropped. Hence the
// optimal cost over macro steps "move to the block, pick, move to a free location, place"
// (first step "move, place" when holding) equals the optimal cost of the PDDL task; only when
// a block is held initially and the goal already holds (it names neither that block nor
// hand-empty) is the empty plan optimal, which the search checks first.
//
// PRUNING. Among the optimal macro plans take one with the fewest steps. It never moves the
// same block twice in a row: a -> b then b -> e costs d(p,a)+d(a,b)+d(b,e)+4c >= d(p,a)+d(a,e)+2c
// (e was free before the first step too, or e = a and both steps are a no-op), so merging saves
// a step at no extra cost. After a macro step the robot stands on the location of the block it
// just placed, so "never pick the block at the robot's location, except in the initial state"
// is a rule on states that keeps that plan: A* on the pruned graph finds the optimal cost.
// Non-goal blocks are interchangeable (costs depend on places only), so a search state is the
// location of each goal block, the set of locations holding non-goal blocks and the robot's
// place: states that differ by a permutation of non-goal blocks have equal cost-to-go.
//
// WHY THE HEURISTIC NEVER OVERESTIMATES. Let c = pick/place cost, r = robot place, T_x the
// target locations of goal block x, nn(l) = min_{m != l} d(m, l). A block is *required* to move
// if it is (i) a goal block outside T_x, (ii) a block on the exact goal location t of another
// goal block that is not at t yet (non-goal, or a goal block already satisfied by its region),
// or (iii) one of the k_R = max(0, o_R - room_R) non-goal blocks that must leave goal region R,
// where o_R counts non-goal blocks in R and room_R = capacity(R) - #goal blocks targeted to R.
// Count (iii) beyond the blocks of (ii) inside R: extra_R = max(0, k_R - x_R), x_R = non-goal
// blocks on exact goal locations in R. Required blocks are distinct, each is moved by at least
// one macro step of its own, and the macro steps of different blocks are disjoint, so:
//  * pick/place: >= 2c per required block;
//  * travel, bound A: the macro steps moving block x carry it from its location l_x to its final
//    location, >= D_x (D_x = d(l_x, T_x) for (i), nn(l_x) for (ii), d(l_x, outside R) for (iii)
//    if x_R = 0, else nn(l_x)); the empty leg into the *first* step moving x starts at the
//    location where the previous step placed a different block (!= l_x, since x still occupies
//    l_x), so it is >= nn(l_x), except for the plan's first step, whose leg is d(r, l_x). So
//    travel >= sum_x (nn(l_x) + D_x) + min(0, min_x (d(r, l_x) - nn(l_x))), where for (iii)
//    the per-block term is replaced by the minimum over the candidate blocks in R and the
//    min over candidates joins the last term;
//  * travel, bound B: for each identified required x the robot must reach l_x and later carry
//    x at least D_x: travel >= max_x (d(r, l_x) + D_x) (triangle inequality).
//  * travel, bound C: for the first two goal blocks x, y of kind (i) the robot visits l_x before
//    T_x and l_y before T_y (first pick before last place) in one of the six orders allowed;
//    the travel between consecutive events is at least their (set) distance.
// h = 2c * #required + max(A, B, C) is therefore a lower bound on the optimal cost-to-go; h = 0
// exactly in goal states. Not necessarily consistent: nodes are reopened when a cheaper path is
// found, which keeps A* optimal with an admissible heuristic. The search stops when the
// smallest f on the open list reaches the cost of the best goal found (an upper bound U).
#include "planner.hpp"

#include <algorithm>
#include <bit>
#include <limits>
#include <stdexcept>

namespace antplan {
namespace {

constexpr int64_t kInf = std::numeric_limits<int64_t>::max() / 4;

inline int bit_width(unsigned v) {
  int w = 0;
  while (v) {
    ++w;
    v >>= 1;
  }
  return w;
}

inline int popcount64(uint64_t x) { return __builtin_popcountll(x); }
inline int ctz64(uint64_t x) { return __builtin_ctzll(x); }

inline uint64_t mix64(uint64_t x) {
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ULL;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebULL;
  x ^= x >> 31;
  return x;
}

using u128 = unsigned __int128;
inline uint64_t hash_key(uint64_t k) { return mix64(k); }
inline uint64_t hash_key(u128 k) { return mix64(uint64_t(k) ^ mix64(uint64_t(k >> 64))); }

//! Search state: goal block locations, non-goal occupancy mask, robot place.
struct SState {
  uint8_t pos[kMaxLocations + 1];
  uint64_t ng;
  int robot;
};

template <class Key>
struct Codec {
  int k, bw;
  bool has_ng;
  Key encode(const SState& s) const {
    Key key = Key(s.robot);
    int shift = bw;
    for (int i = 0; i < k; ++i, shift += bw) key |= Key(s.pos[i]) << shift;
    if (has_ng) key |= Key(s.ng) << shift;
    return key;
  }
  void decode(Key key, SState& s) const {
    const Key m = (Key(1) << bw) - 1;
    s.robot = int(key & m);
    int shift = bw;
    for (int i = 0; i < k; ++i, shift += bw) s.pos[i] = uint8_t((key >> shift) & m);
    s.ng = has_ng ? uint64_t(key >> shift) : 0;
  }
};

template <class Key>
struct Node {
  Key key;
  int64_t g;
  int64_t h;
  int32_t parent;
  int8_t from, to;
};

template <class Key>
struct Slot {
  Key key;
  uint32_t stamp;
  uint32_t idx;
};

struct Entry {
  int64_t f, g;
  uint32_t idx;
};
struct EntryLess {  // max-heap on "priority": smallest f first, then largest g
  bool operator()(const Entry& a, const Entry& b) const {
    return a.f > b.f || (a.f == b.f && a.g < b.g);
  }
};

template <class Key>
struct Workspace {
  std::vector<Node<Key>> nodes;
  std::vector<Slot<Key>> slots;
  std::vector<Entry> heap;
  uint32_t stamp = 0;

  void reset() {
    nodes.clear();
    heap.clear();
    if (slots.empty()) slots.assign(1024, Slot<Key>{Key(0), 0, 0});
    if (++stamp == 0) {  // wrapped: really clear
      for (auto& s : slots) s.stamp = 0;
      stamp = 1;
    }
  }
  void grow() {
    std::vector<Slot<Key>> bigger(slots.size() * 2, Slot<Key>{Key(0), 0, 0});
    const size_t mask = bigger.size() - 1;
    for (uint32_t i = 0; i < nodes.size(); ++i) {
      size_t h = hash_key(nodes[i].key) & mask;
      while (bigger[h].stamp == 1) h = (h + 1) & mask;
      bigger[h] = Slot<Key>{nodes[i].key, 1, i};
    }
    slots.swap(bigger);
    stamp = 1;
  }
  //! Index of the node with this key, creating it (g = kInf) if absent.
  uint32_t find_or_add(Key key, bool& added) {
    if ((nodes.size() + 1) * 2 > slots.size()) grow();
    const size_t mask = slots.size() - 1;
    size_t h = hash_key(key) & mask;
    while (slots[h].stamp == stamp) {
      if (slots[h].key == key) {
        added = false;
        return slots[h].idx;
      }
      h = (h + 1) & mask;
    }
    const uint32_t idx = uint32_t(nodes.size());
    slots[h] = Slot<Key>{key, stamp, idx};
    nodes.push_back(Node<Key>{key, kInf, 0, -1, -1, -1});
    added = true;
    return idx;
  }
};

//! The admissible heuristic of the top comment.
struct Heuristic {
  const Problem& p;
  const CompiledGoal& g;

  //! Travel bound C for two off-target goal blocks x, y: the robot visits l_x (first pick of x)
  //! before T_x (last place of x), and l_y before T_y, in one of six orders; between consecutive
  //! events it travels at least their distance (set distances relax the choice of target).
  int64_t pair_bound(const SState& s, int x, int y, const int64_t* dr) const {
    const int L = p.L;
    const int lx = s.pos[x], ly = s.pos[y];
    const int64_t Dx = g.dT[size_t(x) * L + lx], Dy = g.dT[size_t(y) * L + ly];
    const int64_t ly_Tx = g.dT[size_t(x) * L + ly], lx_Ty = g.dT[size_t(y) * L + lx];
    const int64_t TT = g.dTT[size_t(x) * g.k + y], lxly = p.dist(lx, ly);
    const int64_t a = dr[lx], b = dr[ly];
    int64_t c = a + Dx + ly_Tx + Dy;              // Px Fx Py Fy
    c = std::min(c, a + lxly + ly_Tx + TT);       // Px Py Fx Fy
    c = std::min(c, a + lxly + Dy + TT);          // Px Py Fy Fx
    c = std::min(c, b + Dy + lx_Ty + Dx);         // Py Fy Px Fx
    c = std::min(c, b + lxly + lx_Ty + TT);       // Py Px Fy Fx
    c = std::min(c, b + lxly + Dx + TT);          // Py Px Fx Fy
    return c;
  }

  int64_t operator()(const SState& s) const {
    const int L = p.L;
    const int r = s.robot;
    const int64_t* dr = &p.d[size_t(r) * p.P];
    int n_req = 0;
    int64_t A = 0, B = 0, fd = 0;
    uint64_t sat = 0;
    int off[2] = {-1, -1};
    for (int i = 0; i < g.k; ++i) {
      const int l = s.pos[i];
      if ((g.target[i] >> l) & 1) {
        sat |= uint64_t(1) << l;
      } else {
        if (n_req < 2) off[n_req] = i;
        ++n_req;
        const int64_t c = g.dT[size_t(i) * L + l];
        A += p.nn[l] + c;
        B = std::max(B, dr[l] + c);
        fd = std::min(fd, dr[l] - p.nn[l]);
      }
    }
    if (off[1] >= 0) B = std::max(B, pair_bound(s, off[0], off[1], dr));
    const uint64_t blockers = s.ng | sat;
    for (int i : g.exact_list) {
      const int t = g.exact[i];
      if (s.pos[i] != t && ((blockers >> t) & 1)) {
        ++n_req;
        A += 2 * p.nn[t];
        B = std::max(B, dr[t] + p.nn[t]);
        fd = std::min(fd, dr[t] - p.nn[t]);
      }
    }
    for (size_t j = 0; j < g.regions.size(); ++j) {
      const int over = popcount64(s.ng & g.reg_mask[j]) - g.room[j];
      if (over <= 0) continue;
      const int ex = popcount64(s.ng & g.exact_mask[j]);
      const int extra = over - ex;
      if (extra <= 0) continue;
      uint64_t cand = s.ng & g.reg_mask[j] & ~g.exact_mask[j];
      int64_t best = kInf;
      while (cand) {
        const int l = ctz64(cand);
        cand &= cand - 1;
        const int64_t v = ex == 0 ? g.out_cost[j * L + l] : 2 * p.nn[l];
        best = std::min(best, v);
        fd = std::min(fd, dr[l] - p.nn[l]);
      }
      n_req += extra;
      A += int64_t(extra) * best;
    }
    if (n_req == 0) return 0;
    return 2 * p.pick_place * n_req + std::max(A + fd, B);
  }
};

template <class Key>
Result search(const Problem& p, const CompiledGoal& g, const int32_t* blocks, int robot, int held,
              bool want_plan, int64_t max_nodes) {
  static thread_local Workspace<Key> ws;
  ws.reset();
  Result res;
  const int L = p.L;
  const int n_ng = p.n_blocks - g.k;
  Codec<Key> codec{g.k, bit_width(unsigned(L)), n_ng > 0};
  Heuristic h{p, g};
  const uint64_t all = L == 64 ? ~uint64_t(0) : ((uint64_t(1) << L) - 1);
  const int64_t c2 = 2 * p.pick_place;

  SState s{};
  s.robot = robot;
  s.ng = 0;
  for (int b = 0; b < p.n_blocks; ++b) {
    const int gi = g.goal_index[b];
    if (blocks[b] < 0) continue;
    if (gi >= 0)
      s.pos[gi] = uint8_t(blocks[b]);
    else
      s.ng |= uint64_t(1) << blocks[b];
  }

  int64_t U = kInf;
  int64_t goal_idx = -1;
  auto occupied = [&](const SState& st) {
    uint64_t occ = st.ng;
    for (int i = 0; i < g.k; ++i) occ |= uint64_t(1) << st.pos[i];
    return occ;
  };
  // Insert/relax a successor; returns false if the node limit is hit.
  auto relax = [&](const SState& st, int64_t gn, int32_t parent, int from, int to) {
    ++res.generated;
    if (gn >= U) return true;  // h >= 0
    bool added;
    const uint32_t idx = ws.find_or_add(codec.encode(st), added);
    Node<Key>& nd = ws.nodes[idx];
    if (added) nd.h = h(st);  // h depends on the state only: computed once per state
    else if (nd.g <= gn) return true;
    const int64_t hn = nd.h;
    const int64_t f = gn + hn;
    if (f >= U) return int64_t(ws.nodes.size()) < max_nodes;
    nd.g = gn;
    nd.parent = parent;
    nd.from = int8_t(from);
    nd.to = int8_t(to);
    if (hn == 0) {
      U = gn;
      goal_idx = idx;
    } else {
      ws.heap.push_back(Entry{f, gn, idx});
      std::push_heap(ws.heap.begin(), ws.heap.end(), EntryLess{});
    }
    return int64_t(ws.nodes.size()) < max_nodes;
  };

  int32_t root = -1;
  if (held >= 0) {
    const int gi = g.goal_index[held];
    if (gi < 0 && !g.hand_empty && h(s) == 0) {
      res.cost = 0;
      return res;
    }
    uint64_t occ0 = 0;
    for (int b = 0; b < p.n_blocks; ++b)
      if (blocks[b] >= 0) occ0 |= uint64_t(1) << blocks[b];
    uint64_t free = all & ~occ0;
    while (free) {
      const int b = ctz64(free);
      free &= free - 1;
      SState t = s;
      if (gi >= 0)
        t.pos[gi] = uint8_t(b);
      else
        t.ng |= uint64_t(1) << b;
      t.robot = b;
      if (!relax(t, p.dist(robot, b) + p.pick_place, -1, -1, b)) {
        res.cost = -2;
        return res;
      }
    }
  } else {
    const int64_t h0 = h(s);
    if (h0 == 0) {
      res.cost = 0;
      return res;
    }
    bool added;
    root = int32_t(ws.find_or_add(codec.encode(s), added));
    ws.nodes[root].g = 0;
    ws.nodes[root].h = h0;
    ws.heap.push_back(Entry{h0, 0, uint32_t(root)});
  }

  int8_t occ_goal[kMaxLocations + 1];
  while (!ws.heap.empty()) {
    std::pop_heap(ws.heap.begin(), ws.heap.end(), EntryLess{});
    const Entry e = ws.heap.back();
    ws.heap.pop_back();
    if (e.f >= U) break;
    if (e.g != ws.nodes[e.idx].g) continue;  // stale entry (node was reached more cheaply)
    ++res.expanded;
    SState st;
    codec.decode(ws.nodes[e.idx].key, st);
    const int r = st.robot;
    const bool is_root = int32_t(e.idx) == root;
    for (int l = 0; l < L; ++l) occ_goal[l] = -1;
    for (int i = 0; i < g.k; ++i) occ_goal[st.pos[i]] = int8_t(i);
    const uint64_t occ = occupied(st);
    const uint64_t free_all = all & ~occ;
    uint64_t picks = occ;
    if (!is_root && r < L) picks &= ~(uint64_t(1) << r);
    const int64_t* dr = &p.d[size_t(r) * p.P];
    while (picks) {
      const int a = ctz64(picks);
      picks &= picks - 1;
      const int64_t base = e.g + dr[a] + c2;
      const int64_t* da = &p.d[size_t(a) * p.P];
      const int gi = occ_goal[a];
      uint64_t free = free_all;
      while (free) {
        const int b = ctz64(free);
        free &= free - 1;
        SState t = st;
        if (gi >= 0)
          t.pos[gi] = uint8_t(b);
        else
          t.ng ^= (uint64_t(1) << a) | (uint64_t(1) << b);
        t.robot = b;
        if (!relax(t, base + da[b], int32_t(e.idx), a, b)) {
          res.cost = -2;
          return res;
        }
      }
    }
  }
  if (U >= kInf) {
    res.cost = -1;
    return res;
  }
  res.cost = U;
  if (want_plan) {
    for (int64_t i = goal_idx; i >= 0; i = ws.nodes[i].parent) {
      const auto& nd = ws.nodes[i];
      if (nd.to >= 0) res.macros.emplace_back(nd.from, nd.to);
    }
    std::reverse(res.macros.begin(), res.macros.end());
  }
  return res;
}

}  // namespace

Problem::Problem(const int64_t* cost, int places, const int32_t* loc_region, int n_regions_,
                 int n_blocks_, int64_t pick_place_) {
  if (places < 2 || places > kMaxLocations + 1)
    throw std::invalid_argument("places must be between 2 and " +
                                std::to_string(kMaxLocations + 1) + ", got " +
                                std::to_string(places));
  P = places;
  L = places - 1;
  if (n_regions_ < 1 || n_regions_ > L)
    throw std::invalid_argument("n_regions must be between 1 and the number of locations");
  n_regions = n_regions_;
  if (n_blocks_ < 0 || n_blocks_ > L)
    throw std::invalid_argument("n_blocks must be between 0 and the number of locations");
  n_blocks = n_blocks_;
  if (pick_place_ < 0 || pick_place_ > kMaxCost)
    throw std::invalid_argument("pick_place cost must be in [0, 2^40]");
  pick_place = pick_place_;
  d.assign(cost, cost + size_t(P) * P);
  for (int a = 0; a < P; ++a) {
    for (int b = 0; b < P; ++b) {
      const int64_t x = dist(a, b);
      if (x < 0 || x > kMaxCost)
        throw std::invalid_argument("move cost [" + std::to_string(a) + "," + std::to_string(b) +
                                    "] = " + std::to_string(x) + " is outside [0, 2^40]");
      if (a == b && x != 0) throw std::invalid_argument("move cost diagonal must be zero");
      if (x != dist(b, a)) throw std::invalid_argument("move costs must be symmetric");
    }
  }
  for (int a = 0; a < P; ++a)
    for (int b = 0; b < P; ++b)
      for (int c = 0; c < P; ++c)
        if (dist(a, c) > dist(a, b) + dist(b, c))
          throw std::invalid_argument(
              "move costs violate the triangle inequality at (" + std::to_string(a) + "," +
              std::to_string(b) + "," + std::to_string(c) + ")");
  region.assign(loc_region, loc_region + L);
  region_mask.assign(n_regions, 0);
  capacity.assign(n_regions, 0);
  for (int l = 0; l < L; ++l) {
    if (region[l] < 0 || region[l] >= n_regions)
      throw std::invalid_argument("location " + std::to_string(l) + " has region " +
                                  std::to_string(region[l]) + ", outside [0, n_regions)");
    region_mask[region[l]] |= uint64_t(1) << l;
    ++capacity[region[l]];
  }
  nn.assign(L, 0);
  for (int l = 0; l < L; ++l) {
    int64_t best = kInf;
    for (int m = 0; m < L; ++m)
      if (m != l) best = std::min(best, dist(m, l));
    nn[l] = best >= kInf ? 0 : best;
  }
  dout.assign(size_t(n_regions) * L, 0);
  for (int R = 0; R < n_regions; ++R)
    for (int l = 0; l < L; ++l) {
      int64_t best = kInf;
      for (int m = 0; m < L; ++m)
        if (region[m] != R) best = std::min(best, dist(l, m));
      dout[size_t(R) * L + l] = best >= kInf ? 0 : best;
    }
}

CompiledGoal::CompiledGoal(const Problem& p, const int32_t* reg, const int32_t* loc, int n,
                           bool hand_empty_) {
  if (n != p.n_blocks)
    throw std::invalid_argument("goal arrays have " + std::to_string(n) +
                                " entries, the environment has " + std::to_string(p.n_blocks) +
                                " blocks");
  hand_empty = hand_empty_;
  goal_index.assign(n, -1);
  std::vector<int> count(p.n_regions, 0);
  uint64_t used = 0;
  for (int b = 0; b < n; ++b) {
    const int R = reg[b], l = loc[b];
    if (R < -1 || R >= p.n_regions)
      throw std::invalid_argument("goal region " + std::to_string(R) + " of block " +
                                  std::to_string(b) + " is out of range");
    if (l < -1 || l >= p.L)
      throw std::invalid_argument("goal location " + std::to_string(l) + " of block " +
                                  std::to_string(b) + " is out of range");
    if (R < 0 && l < 0) continue;
    if (R >= 0 && l >= 0 && p.region[l] != R)
      throw std::invalid_argument("goal puts block " + std::to_string(b) +
                                  " at a location outside its goal region");
    if (l >= 0) {
      if ((used >> l) & 1)
        throw std::invalid_argument("goal puts two blocks at location " + std::to_string(l));
      used |= uint64_t(1) << l;
    }
    const int region_id = l >= 0 ? p.region[l] : R;
    if (++count[region_id] > p.capacity[region_id])
      throw std::invalid_argument("goal needs more blocks in region " + std::to_string(region_id) +
                                  " than it holds");
    goal_index[b] = k++;
    block.push_back(b);
    exact.push_back(l);
    target.push_back(l >= 0 ? (uint64_t(1) << l) : p.region_mask[R]);
  }
  dT.assign(size_t(k) * p.L, 0);
  for (int i = 0; i < k; ++i)
    for (int l = 0; l < p.L; ++l) {
      int64_t best = kInf;
      for (int t = 0; t < p.L; ++t)
        if ((target[i] >> t) & 1) best = std::min(best, p.dist(l, t));
      dT[size_t(i) * p.L + l] = best;
    }
  dTT.assign(size_t(k) * k, 0);
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) {
      int64_t best = kInf;
      for (int t = 0; t < p.L; ++t)
        if ((target[i] >> t) & 1) best = std::min(best, dT[size_t(j) * p.L + t]);
      dTT[size_t(i) * k + j] = best;
    }
  for (int i = 0; i < k; ++i)
    if (exact[i] >= 0) {
      exact_list.push_back(i);
      exact_all |= uint64_t(1) << exact[i];
    }
  for (int R = 0; R < p.n_regions; ++R) {
    if (count[R] == 0) continue;
    regions.push_back(R);
    reg_mask.push_back(p.region_mask[R]);
    exact_mask.push_back(p.region_mask[R] & exact_all);
    room.push_back(p.capacity[R] - count[R]);
    for (int l = 0; l < p.L; ++l) out_cost.push_back(p.nn[l] + p.dout[size_t(R) * p.L + l]);
  }
}

std::string check_state(const Problem& p, const int32_t* blocks, int n, int robot, int held) {
  if (n != p.n_blocks)
    return "state has " + std::to_string(n) + " blocks, the environment has " +
           std::to_string(p.n_blocks);
  if (robot < 0 || robot > p.L)
    return "robot place " + std::to_string(robot) + " is outside [0, " + std::to_string(p.L) + "]";
  if (held < -1 || held >= n)
    return "held block " + std::to_string(held) + " is out of range";
  uint64_t used = 0;
  for (int b = 0; b < n; ++b) {
    const int l = blocks[b];
    if (l == -1) {
      if (held != b) return "block " + std::to_string(b) + " is marked held but held is " +
                            std::to_string(held);
      continue;
    }
    if (l < 0 || l >= p.L)
      return "block " + std::to_string(b) + " is at location " + std::to_string(l) +
             ", outside [0, " + std::to_string(p.L) + ")";
    if ((used >> l) & 1) return "two blocks at location " + std::to_string(l);
    used |= uint64_t(1) << l;
  }
  if (held >= 0 && blocks[held] != -1)
    return "held block " + std::to_string(held) + " is also at a location";
  return {};
}

Result solve(const Problem& p, const CompiledGoal& g, const int32_t* blocks, int robot, int held,
             bool want_plan, int64_t max_nodes) {
  const int bw = bit_width(unsigned(p.L));
  const int n_ng = p.n_blocks - g.k;
  const int bits = bw * (1 + g.k) + (n_ng > 0 ? p.L : 0);
  if (bits <= 64) return search<uint64_t>(p, g, blocks, robot, held, want_plan, max_nodes);
  if (bits <= 128) return search<u128>(p, g, blocks, robot, held, want_plan, max_nodes);
  throw std::invalid_argument("problem too large for the native planner (state needs " +
                              std::to_string(bits) + " bits, at most 128)");
}

int64_t lower_bound(const Problem& p, const CompiledGoal& g, const int32_t* blocks, int robot,
                    int held) {
  if (held >= 0) return 0;  // the heuristic reads hand-empty states only
  SState s{};
  s.robot = robot;
  s.ng = 0;
  for (int b = 0; b < p.n_blocks; ++b) {
    const int gi = g.goal_index[b];
    if (blocks[b] < 0) return 0;
    if (gi >= 0)
      s.pos[gi] = uint8_t(blocks[b]);
    else
      s.ng |= uint64_t(1) << blocks[b];
  }
  return Heuristic{p, g}(s);
}

std::vector<int> macro_end(const Problem& p, std::vector<int32_t>& blocks, int& robot, int& held,
                           const std::vector<Macro>& macros) {
  int where[kMaxLocations + 1];
  for (int l = 0; l < p.L; ++l) where[l] = -1;
  for (int b = 0; b < int(blocks.size()); ++b)
    if (blocks[b] >= 0) where[blocks[b]] = b;
  std::vector<int> order;
  for (const Macro& m : macros) {
    const int a = m.first, t = m.second;
    int b = held;
    if (a >= 0) {
      if (a >= p.L || held >= 0 || where[a] < 0)
        throw std::invalid_argument("macro plan: nothing to pick at " + std::to_string(a));
      b = where[a];
      where[a] = -1;
    }
    if (b < 0 || t < 0 || t >= p.L || where[t] >= 0)
      throw std::invalid_argument("macro plan: cannot place at " + std::to_string(t));
    blocks[b] = t;
    where[t] = b;
    held = -1;
    robot = t;
    order.erase(std::remove(order.begin(), order.end(), b), order.end());
    order.push_back(b);
  }
  return order;
}

namespace {

//! The lexicographic enumeration of goals._enumerate, as a depth-first search.
struct Placements {
  const std::vector<std::vector<int>>& allowed;
  const std::vector<int>& mine;
  const int32_t* start;
  const std::vector<int>& moving;
  int n_blocks, limit, keep;
  Candidates& out;
  std::vector<int> chosen;
  uint64_t used = 0;
  int count = 0;

  //! False once the cap is reached (stop).
  bool rec(size_t i) {
    if (i == allowed.size()) {
      if (chosen == mine) return true;
      if (++count >= limit) {
        out.capped = true;
        return false;
      }
      if (count < keep) {  // row 0 is the end state
        const size_t at = out.rows.size();
        out.rows.insert(out.rows.end(), start, start + n_blocks);
        for (size_t j = 0; j < moving.size(); ++j) out.rows[at + moving[j]] = chosen[j];
        out.rows.push_back(chosen.back());
      }
      return true;
    }
    for (int loc : allowed[i]) {
      if ((used >> loc) & 1) continue;
      used |= uint64_t(1) << loc;
      chosen[i] = loc;
      const bool go_on = rec(i + 1);
      used &= ~(uint64_t(1) << loc);
      if (!go_on) return false;
    }
    return true;
  }
};

}  // namespace

Candidates alternate_goal_states(const Problem& p, const int32_t* start, const int32_t* end,
                                 int end_robot, const std::vector<int>& moving,
                                 const int32_t* target, int limit, int keep) {
  Candidates out;
  const int n = p.n_blocks;
  if (keep > 0) {
    out.rows.assign(end, end + n);
    out.rows.push_back(end_robot);
  }
  out.total = 1;
  if (moving.empty()) return out;
  std::vector<char> is_moving(n, 0);
  for (int b : moving) is_moving[b] = 1;
  uint64_t taken = 0;
  for (int b = 0; b < n; ++b)
    if (!is_moving[b] && start[b] >= 0) taken |= uint64_t(1) << start[b];
  std::vector<std::vector<int>> allowed(moving.size());
  std::vector<int> mine(moving.size());
  for (size_t i = 0; i < moving.size(); ++i) {
    const int b = moving[i];
    mine[i] = end[b];
    for (int l = 0; l < p.L; ++l)
      if (!((taken >> l) & 1) && (target[b] < 0 || p.region[l] == target[b]))
        allowed[i].push_back(l);
  }
  Placements walk{allowed, mine, start, moving, n, limit, keep, out,
                  std::vector<int>(moving.size(), -1)};
  walk.rec(0);
  out.total = 1 + walk.count;
  return out;
}

}  // namespace antplan
