// Preparation's hill-climbing on the exact V_AP (anticipation/prepare.py::_climb_exact), fused:
// one call per preparation instead of a Python round trip per task plan, bound and V_AP batch.
//
// The algorithm is _climb_exact's, step for step, so the result is bit for bit the same:
//  * round i takes task t = drawn[i]; its optimal plan from the current state is the one
//    `solve` finds (the Python path plans with the same function);
//  * the waypoints of a plan are the states after each macro step (after every `place`, hand
//    empty), with the plan's cost and primitive action count so far (expand_macros' counting);
//  * a waypoint's exact V_AP is needed only where its bound, the P-weighted heuristic
//    `lower_bound` of every task, is below the current value; V_AP and the bound are summed in
//    task order, one product and one addition per task (anticipation/cost.py::expected_cost;
//    this file is compiled with -ffp-contract=off, so no fused multiply-add changes a bit);
//  * the lowest waypoint of the plan (the first of equals) is a move if it is below the current
//    value; a task met again before the state changes reuses its answer.
// Task costs of every state whose V_AP was computed are kept in the Oracle (per environment).
#include "oracle.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace antplan {

std::vector<Waypoint> waypoints(const Problem& p, std::vector<int32_t> blocks, int robot,
                                int held, const std::vector<Macro>& plan) {
  int where[kMaxLocations + 1];
  for (int l = 0; l < p.L; ++l) where[l] = -1;
  for (int b = 0; b < int(blocks.size()); ++b)
    if (blocks[b] >= 0) where[blocks[b]] = b;
  std::vector<Waypoint> out;
  int64_t cost = 0;
  int n_actions = 0;
  for (const Macro& m : plan) {
    const int a = m.first, t = m.second;
    int b = held;
    if (a >= 0) {
      b = where[a];
      where[a] = -1;
      cost += p.dist(robot, a) + p.pick_place;
      n_actions += (robot != a) + 1;
      robot = a;
    }
    if (b < 0 || t < 0 || t >= p.L || where[t] >= 0)
      throw std::invalid_argument("macro plan: cannot place at " + std::to_string(t));
    cost += p.dist(robot, t) + p.pick_place;
    n_actions += (robot != t) + 1;
    blocks[size_t(b)] = t;
    where[t] = b;
    held = -1;
    robot = t;
    out.push_back(Waypoint{blocks, robot, cost, n_actions, int(&m - plan.data()) + 1});
  }
  return out;
}

namespace {

std::string state_key(const std::vector<int32_t>& blocks, int robot, int held) {
  std::string k(reinterpret_cast<const char*>(blocks.data()), blocks.size() * sizeof(int32_t));
  k.push_back(char(robot));
  k.push_back(char(held + 1));
  return k;
}

}  // namespace

double Oracle::weighted(const std::vector<int64_t>& costs) const {
  double acc = 0.0;
  for (size_t j = 0; j < costs.size(); ++j) acc += double(costs[j]) * probs[j];
  return acc;
}

const std::vector<int64_t>& Oracle::task_costs(const std::vector<int32_t>& blocks, int robot,
                                               int held) {
  const std::string key = state_key(blocks, robot, held);
  auto it = memo.find(key);
  if (it != memo.end()) return it->second;
  std::vector<int64_t> row(goals.size());
  for (size_t j = 0; j < goals.size(); ++j) {
    const Result r = solve(*problem, *goals[j], blocks.data(), robot, held, false, max_nodes);
    if (r.cost == -2) throw std::runtime_error("search node limit exceeded");
    if (r.cost < 0) throw unsolvable_task(int(j));
    row[j] = r.cost;
  }
  if (memo.size() >= memo_states) memo.clear();
  return memo.emplace(key, std::move(row)).first->second;
}

double Oracle::bound(const std::vector<int32_t>& blocks, int robot, int held) const {
  double acc = 0.0;
  for (size_t j = 0; j < goals.size(); ++j)
    acc += double(lower_bound(*problem, *goals[j], blocks.data(), robot, held)) * probs[j];
  return acc;
}

// -- the oracle's decision ----------------------------------------------------------------------
// Anticipatory.__call__ with exact_ends and Alg. 1, step for step, so that the choice and the
// reported values are bit for bit the Python path's: the myopic plan and G_tau of `decide`; each
// candidate planned to its placement (plan_ends); then _bounded_exact on the costs (divided by
// the weight unless it is 1) with bounds from the tasks' heuristics, candidates in the stable
// order of cost + bound, exact V_AP in batches of 8 until the key exceeds the best exact total
// (plus _slack); finally _pick: argmin of cost + V (cost + w V unless w = 1), ties to the myopic.
namespace {
constexpr size_t kBatch = 8;
double slack(double best) { return 1e-9 * (1.0 + std::fabs(best)); }
}  // namespace

Decision Oracle::decide(const std::vector<int32_t>& blocks, int robot, int held,
                        const CompiledGoal& goal, const int32_t* target, int limit,
                        double weight) {
  const Problem& p = *problem;
  Decision d;
  d.plan = solve(p, goal, blocks.data(), robot, held, true, max_nodes);
  if (d.plan.cost == -2) throw std::runtime_error("search node limit exceeded");
  d.end_blocks = blocks;
  d.end_robot = robot;
  d.end_held = held;
  if (d.plan.cost < 0) return d;
  const std::vector<int> moving = macro_end(p, d.end_blocks, d.end_robot, d.end_held,
                                            d.plan.macros);
  const Candidates c = alternate_goal_states(p, blocks.data(), d.end_blocks.data(), d.end_robot,
                                             moving, target, limit, limit);
  d.total = c.total;
  d.capped = c.capped;
  d.cost = d.plan.cost;
  d.macros = d.plan.macros;
  d.blocks = d.end_blocks;
  d.robot = d.end_robot;
  if (c.capped || c.total == 1) {
    if (!c.capped) d.myopic_estimate = d.estimate = 0;
    return d;
  }
  const int n = p.n_blocks;
  const size_t N = size_t(c.total);
  const std::vector<int32_t> none(size_t(n), -1);
  // plans to every candidate placement: cost and end (index 0: the myopic plan)
  std::vector<double> costs(N);
  std::vector<std::vector<int32_t>> ends(N);
  std::vector<int> end_robot(N);
  std::vector<Result> plans(N);
  costs[0] = double(d.plan.cost);
  ends[0] = d.end_blocks;
  end_robot[0] = d.end_robot;
  for (size_t i = 1; i < N; ++i) {
    const CompiledGoal g(p, none.data(), c.rows.data() + i * size_t(n + 1), n, false);
    plans[i] = solve(p, g, blocks.data(), robot, held, true, max_nodes);
    ends[i] = blocks;
    end_robot[i] = robot;
    int h = held;
    if (plans[i].cost >= 0) macro_end(p, ends[i], end_robot[i], h, plans[i].macros);
    if (plans[i].cost == -2) costs[i] = std::numeric_limits<double>::infinity();
    else if (plans[i].cost < 0) throw std::runtime_error("an alternate goal state is unsolvable");
    else costs[i] = double(plans[i].cost);
  }
  // _bounded_exact on cost / weight + V_AP
  std::vector<double> scaled(N), value(N), key(N);
  std::vector<char> exact(N, 0);
  for (size_t i = 0; i < N; ++i) {
    scaled[i] = weight == 1.0 ? costs[i] : costs[i] / weight;
    value[i] = bound(ends[i], end_robot[i], -1);
    key[i] = scaled[i] + value[i];
  }
  auto exact_rows = [&](const std::vector<size_t>& rows) {
    double least = std::numeric_limits<double>::infinity();
    for (size_t r : rows) {
      value[r] = weighted(task_costs(ends[r], end_robot[r], -1));
      exact[r] = 1;
      least = std::min(least, scaled[r] + value[r]);
    }
    return least;
  };
  std::vector<size_t> order(N);
  std::iota(order.begin(), order.end(), size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return key[a] < key[b]; });
  double best = std::numeric_limits<double>::infinity();
  std::vector<size_t> todo{0};
  for (size_t i : order) {
    if (i == 0) continue;
    if (!todo.empty() && (todo.size() >= kBatch || key[i] > best + slack(best))) {
      best = std::min(best, exact_rows(todo));
      todo.clear();
    }
    if (key[i] > best + slack(best)) break;
    todo.push_back(i);
  }
  if (!todo.empty()) exact_rows(todo);
  // _pick
  size_t chosen = 0;
  double least = 0;
  for (size_t i = 0; i < N; ++i) {
    const double total = weight == 1.0 ? costs[i] + value[i] : costs[i] + weight * value[i];
    if (i == 0 || total < least) {
      least = total;
      chosen = i;
    }
  }
  const double total0 = weight == 1.0 ? costs[0] + value[0] : costs[0] + weight * value[0];
  if (!(least < total0)) chosen = 0;
  d.chosen = int(chosen);
  d.estimate = value[chosen];
  d.myopic_estimate = value[0];
  if (chosen > 0) {
    d.cost = plans[chosen].cost;
    d.macros = plans[chosen].macros;
    d.blocks = ends[chosen];
    d.robot = end_robot[chosen];
  }
  return d;
}

ClimbResult Oracle::climb(std::vector<int32_t> blocks, int robot, int held,
                          const std::vector<int32_t>& drawn) {
  ClimbResult out;
  double current = weighted(task_costs(blocks, robot, held));
  out.initial = current;
  struct Hit {
    bool found = false;
    double value = 0;
    Waypoint way;
    std::vector<Macro> plan;
  };
  std::vector<int> seen(goals.size(), 0);  // 0: not yet, 1: no move, 2: a move (in hits)
  std::vector<Hit> hits(goals.size());
  out.trace.reserve(drawn.size());
  for (size_t i = 0; i < drawn.size(); ++i) {
    const int t = drawn[i];
    if (t < 0 || size_t(t) >= goals.size()) throw std::invalid_argument("task index out of range");
    if (!seen[size_t(t)]) {
      const Result r = solve(*problem, *goals[size_t(t)], blocks.data(), robot, held, true,
                             max_nodes);
      if (r.cost == -2) throw std::runtime_error("search node limit exceeded");
      if (r.cost < 0) throw unsolvable_task(t);
      Hit h;
      for (Waypoint& w : waypoints(*problem, blocks, robot, held, r.macros)) {
        if (!(bound(w.blocks, w.robot, -1) < current)) continue;
        const double v = weighted(task_costs(w.blocks, w.robot, -1));
        if (v < current && (!h.found || v < h.value)) {
          h.found = true;
          h.value = v;
          h.way = std::move(w);
        }
      }
      if (h.found) h.plan.assign(r.macros.begin(), r.macros.begin() + h.way.macros);
      seen[size_t(t)] = h.found ? 2 : 1;
      hits[size_t(t)] = std::move(h);
    }
    if (seen[size_t(t)] == 2) {
      Hit& h = hits[size_t(t)];
      out.moves.push_back(Move{int(i), t, h.way.cost, h.way.n_actions, h.plan});
      blocks = h.way.blocks;
      robot = h.way.robot;
      held = -1;
      current = h.value;
      std::fill(seen.begin(), seen.end(), 0);
    }
    out.trace.push_back(current);
  }
  out.blocks = blocks;
  out.robot = robot;
  out.held = held;
  return out;
}

}  // namespace antplan
