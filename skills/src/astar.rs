//! A* on an 8-connected grid with the octile heuristic, several goals (each with its own
//! terminal cost) and deterministic tie-breaking.
//!
//! Steps cost their length in cells (1 or √2) times `1 + penalty(destination)`; diagonal steps
//! may not cut the corner of an impassable cell. The goals are joined to a virtual sink through
//! edges of their terminal cost, so the search returns the goal minimising path cost plus
//! terminal cost. Ties between equal priorities are broken by larger cost-so-far, then by the
//! smaller cell index, so the result never depends on hash or heap order.

use crate::grid::{Cell, NEIGHBOURS};
use std::cmp::Ordering;
use std::collections::{BTreeMap, BinaryHeap};

/// A grid the search runs on.
pub trait GridGraph {
    /// Cells along x and y.
    fn size(&self) -> (usize, usize);
    /// Whether the cell may be entered.
    fn passable(&self, c: Cell) -> bool;
    /// Non-negative extra cost per unit step into the cell.
    fn penalty(&self, _c: Cell) -> f64 {
        0.0
    }
}

/// A goal cell with its terminal cost (in cells, ≥ 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Goal {
    /// The cell.
    pub cell: Cell,
    /// Cost added when the path ends here.
    pub cost: f64,
}

/// A found path.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    /// Cells from start to goal, both included.
    pub cells: Vec<Cell>,
    /// Path cost plus the goal's terminal cost, in cells.
    pub cost: f64,
    /// Index of the reached goal in the goal list.
    pub goal: usize,
}

/// Octile distance between two cells, in cells.
pub fn octile(a: Cell, b: Cell) -> f64 {
    let dx = (a.0 - b.0).abs() as f64;
    let dy = (a.1 - b.1).abs() as f64;
    let (lo, hi) = if dx < dy { (dx, dy) } else { (dy, dx) };
    hi + (std::f64::consts::SQRT_2 - 1.0) * lo
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Entry {
    f: f64,
    g: f64,
    node: usize,
}

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        // BinaryHeap is a max-heap: reverse f, prefer larger g, then smaller node index.
        other
            .f
            .total_cmp(&self.f)
            .then_with(|| self.g.total_cmp(&other.g))
            .then_with(|| other.node.cmp(&self.node))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// The grid's cells as row-major indices and back.
#[derive(Debug, Clone, Copy)]
struct Layout {
    w: usize,
    h: usize,
}

impl Layout {
    fn inside(&self, c: Cell) -> bool {
        c.0 >= 0 && c.1 >= 0 && (c.0 as usize) < self.w && (c.1 as usize) < self.h
    }

    fn idx(&self, c: Cell) -> usize {
        c.1 as usize * self.w + c.0 as usize
    }

    fn cell(&self, i: usize) -> Cell {
        ((i % self.w) as i64, (i / self.w) as i64)
    }
}

/// Terminal cost per goal cell index (the cheapest when listed twice) and its goal index;
/// goals outside the grid, impassable or with a non-finite or negative cost are left out.
fn terminal_costs<G: GridGraph + ?Sized>(
    graph: &G,
    layout: Layout,
    goals: &[Goal],
) -> BTreeMap<usize, (f64, usize)> {
    let mut terminal: BTreeMap<usize, (f64, usize)> = Default::default();
    for (gi, goal) in goals.iter().enumerate() {
        if !layout.inside(goal.cell)
            || !goal.cost.is_finite()
            || goal.cost < 0.0
            || !graph.passable(goal.cell)
        {
            continue;
        }
        let e = terminal
            .entry(layout.idx(goal.cell))
            .or_insert((goal.cost, gi));
        if goal.cost < e.0 {
            *e = (goal.cost, gi);
        }
    }
    terminal
}

/// The search's bookkeeping over the cells and the virtual sink.
struct Frontier {
    g_cost: Vec<f64>,
    parent: Vec<usize>,
    closed: Vec<bool>,
    heap: BinaryHeap<Entry>,
}

impl Frontier {
    fn new(nodes: usize) -> Self {
        Frontier {
            g_cost: vec![f64::INFINITY; nodes],
            parent: vec![usize::MAX; nodes],
            closed: vec![false; nodes],
            heap: BinaryHeap::new(),
        }
    }

    /// Reaching `node` from `from` at cost `g`: when that is cheaper than known, records it
    /// and queues `node` at priority `f()`.
    fn relax(&mut self, node: usize, from: usize, g: f64, f: impl FnOnce() -> f64) {
        if g < self.g_cost[node] {
            self.g_cost[node] = g;
            self.parent[node] = from;
            self.heap.push(Entry { f: f(), g, node });
        }
    }

    /// The cells from the start to `goal_node`, both included.
    fn path_to(&self, goal_node: usize, layout: Layout) -> Vec<Cell> {
        let mut cells = vec![layout.cell(goal_node)];
        let mut cur = goal_node;
        while self.parent[cur] != usize::MAX {
            cur = self.parent[cur];
            cells.push(layout.cell(cur));
        }
        cells.reverse();
        cells
    }
}

/// Searches from `start` to the cheapest of `goals`. Goals outside the grid, impassable goals
/// and goals with a non-finite or negative cost are ignored. The start must be passable.
pub fn search<G: GridGraph + ?Sized>(graph: &G, start: Cell, goals: &[Goal]) -> Option<Path> {
    let (w, h) = graph.size();
    let layout = Layout { w, h };
    if !layout.inside(start) || !graph.passable(start) {
        return None;
    }
    let n = w * h;
    let sink = n;
    let terminal = terminal_costs(graph, layout, goals);
    if terminal.is_empty() {
        return None;
    }
    let goal_list: Vec<(Cell, f64)> = terminal
        .iter()
        .map(|(&i, &(c, _))| (layout.cell(i), c))
        .collect();
    let heuristic = |c: Cell| {
        goal_list
            .iter()
            .map(|&(g, cost)| octile(c, g) + cost)
            .fold(f64::INFINITY, f64::min)
    };
    let mut frontier = Frontier::new(n + 1);
    let s = layout.idx(start);
    frontier.g_cost[s] = 0.0;
    frontier.heap.push(Entry {
        f: heuristic(start),
        g: 0.0,
        node: s,
    });
    while let Some(Entry { g, node, .. }) = frontier.heap.pop() {
        if frontier.closed[node] || g > frontier.g_cost[node] {
            continue;
        }
        frontier.closed[node] = true;
        if node == sink {
            let goal_node = frontier.parent[sink];
            let goal = terminal.get(&goal_node).map_or(0, |&(_, gi)| gi);
            return Some(Path {
                cells: frontier.path_to(goal_node, layout),
                cost: g,
                goal,
            });
        }
        let c = layout.cell(node);
        if let Some(&(tc, _)) = terminal.get(&node) {
            let ng = g + tc;
            frontier.relax(sink, node, ng, || ng);
        }
        for (dx, dy) in NEIGHBOURS {
            let nc = (c.0 + dx, c.1 + dy);
            if !layout.inside(nc) || !graph.passable(nc) {
                continue;
            }
            let diagonal = dx != 0 && dy != 0;
            if diagonal && !(graph.passable((c.0 + dx, c.1)) && graph.passable((c.0, c.1 + dy))) {
                continue;
            }
            let ni = layout.idx(nc);
            if frontier.closed[ni] {
                continue;
            }
            let step = if diagonal {
                std::f64::consts::SQRT_2
            } else {
                1.0
            };
            let ng = g + step * (1.0 + graph.penalty(nc).max(0.0));
            frontier.relax(ni, node, ng, || ng + heuristic(nc));
        }
    }
    None
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A plain boolean grid for tests.
    pub(crate) struct Bools {
        pub w: usize,
        pub h: usize,
        pub free: Vec<bool>,
    }

    impl GridGraph for Bools {
        fn size(&self) -> (usize, usize) {
            (self.w, self.h)
        }
        fn passable(&self, c: Cell) -> bool {
            c.0 >= 0
                && c.1 >= 0
                && (c.0 as usize) < self.w
                && (c.1 as usize) < self.h
                && self.free[c.1 as usize * self.w + c.0 as usize]
        }
    }

    fn parse(rows: &[&str]) -> Bools {
        let h = rows.len();
        let w = rows[0].len();
        let mut free = vec![false; w * h];
        // Row 0 of the text is the top (largest y).
        for (r, row) in rows.iter().enumerate() {
            for (x, ch) in row.chars().enumerate() {
                free[(h - 1 - r) * w + x] = ch != '#';
            }
        }
        Bools { w, h, free }
    }

    /// Dijkstra over the same move set, the reference for optimality.
    fn dijkstra(g: &Bools, start: Cell, goals: &[Goal]) -> Option<f64> {
        let n = g.w * g.h;
        let mut dist = vec![f64::INFINITY; n];
        let idx = |c: Cell| c.1 as usize * g.w + c.0 as usize;
        if !g.passable(start) {
            return None;
        }
        dist[idx(start)] = 0.0;
        let mut done = vec![false; n];
        loop {
            let mut best = None;
            for i in 0..n {
                if !done[i] && dist[i].is_finite() && best.is_none_or(|b: usize| dist[i] < dist[b])
                {
                    best = Some(i);
                }
            }
            let Some(b) = best else { break };
            done[b] = true;
            let c = ((b % g.w) as i64, (b / g.w) as i64);
            for (dx, dy) in NEIGHBOURS {
                let nc = (c.0 + dx, c.1 + dy);
                if !g.passable(nc) {
                    continue;
                }
                let diag = dx != 0 && dy != 0;
                if diag && !(g.passable((c.0 + dx, c.1)) && g.passable((c.0, c.1 + dy))) {
                    continue;
                }
                let step = if diag { std::f64::consts::SQRT_2 } else { 1.0 };
                let ni = idx(nc);
                dist[ni] = dist[ni].min(dist[b] + step);
            }
        }
        goals
            .iter()
            .filter(|gl| g.passable(gl.cell))
            .map(|gl| dist[idx(gl.cell)] + gl.cost)
            .fold(None, |acc: Option<f64>, d| {
                if d.is_finite() {
                    Some(acc.map_or(d, |a| a.min(d)))
                } else {
                    acc
                }
            })
    }

    fn path_cost(p: &Path) -> f64 {
        p.cells
            .windows(2)
            .map(|w| {
                if w[0].0 != w[1].0 && w[0].1 != w[1].1 {
                    std::f64::consts::SQRT_2
                } else {
                    1.0
                }
            })
            .sum()
    }

    fn valid(g: &Bools, p: &Path) -> bool {
        p.cells.iter().all(|&c| g.passable(c))
            && p.cells.windows(2).all(|w| {
                let (dx, dy) = (w[1].0 - w[0].0, w[1].1 - w[0].1);
                dx.abs() <= 1
                    && dy.abs() <= 1
                    && (dx, dy) != (0, 0)
                    && (dx == 0
                        || dy == 0
                        || (g.passable((w[0].0 + dx, w[0].1)) && g.passable((w[0].0, w[0].1 + dy))))
            })
    }

    #[test]
    fn straight_and_diagonal_optimal_paths() {
        let g = parse(&[".....", ".....", "....."]);
        let p = search(
            &g,
            (0, 0),
            &[Goal {
                cell: (4, 2),
                cost: 0.0,
            }],
        )
        .expect("path");
        assert!((p.cost - (2.0 + 2.0 * std::f64::consts::SQRT_2)).abs() < 1e-12);
        assert_eq!(p.cells.first(), Some(&(0, 0)));
        assert_eq!(p.cells.last(), Some(&(4, 2)));
        assert_eq!(p.cells.len(), 5);
    }

    #[test]
    fn goes_around_a_wall() {
        let g = parse(&[".......", "...#...", "...#...", "...#...", "......."]);
        let p = search(
            &g,
            (0, 2),
            &[Goal {
                cell: (6, 2),
                cost: 0.0,
            }],
        )
        .expect("path");
        assert!(valid(&g, &p));
        let best = dijkstra(
            &g,
            (0, 2),
            &[Goal {
                cell: (6, 2),
                cost: 0.0,
            }],
        )
        .expect("reference");
        assert!((p.cost - best).abs() < 1e-9, "{} vs {best}", p.cost);
        assert!((path_cost(&p) - p.cost).abs() < 1e-9);
    }

    #[test]
    fn no_path_to_an_enclosed_goal() {
        let g = parse(&[".......", "..###..", "..#.#..", "..###..", "......."]);
        assert!(
            search(
                &g,
                (0, 0),
                &[Goal {
                    cell: (3, 2),
                    cost: 0.0
                }]
            )
            .is_none()
        );
        assert!(search(&g, (0, 0), &[]).is_none());
        // An impassable start has no path either.
        assert!(
            search(
                &g,
                (2, 2),
                &[Goal {
                    cell: (0, 0),
                    cost: 0.0
                }]
            )
            .is_none()
        );
    }

    #[test]
    fn diagonals_do_not_cut_corners() {
        let g = parse(&[".#", "#."]);
        assert!(
            search(
                &g,
                (0, 0),
                &[Goal {
                    cell: (1, 1),
                    cost: 0.0
                }]
            )
            .is_none()
        );
    }

    #[test]
    fn multi_goal_takes_the_cheapest_including_terminal_cost() {
        let g = parse(&["..........."]);
        let goals = [
            Goal {
                cell: (10, 0),
                cost: 0.0,
            },
            Goal {
                cell: (2, 0),
                cost: 9.0,
            },
            Goal {
                cell: (0, 0),
                cost: 20.0,
            },
        ];
        let p = search(&g, (4, 0), &goals).expect("path");
        assert_eq!(p.goal, 0);
        assert!((p.cost - 6.0).abs() < 1e-12);
        let goals = [
            Goal {
                cell: (10, 0),
                cost: 0.0,
            },
            Goal {
                cell: (2, 0),
                cost: 3.0,
            },
        ];
        let p = search(&g, (4, 0), &goals).expect("path");
        assert_eq!(p.goal, 1);
        assert!((p.cost - 5.0).abs() < 1e-12);
    }

    #[test]
    fn ties_are_broken_deterministically() {
        let g = parse(&["...", "...", "..."]);
        let a = search(
            &g,
            (0, 0),
            &[
                Goal {
                    cell: (2, 0),
                    cost: 0.0,
                },
                Goal {
                    cell: (0, 2),
                    cost: 0.0,
                },
            ],
        )
        .expect("path");
        for _ in 0..5 {
            let b = search(
                &g,
                (0, 0),
                &[
                    Goal {
                        cell: (2, 0),
                        cost: 0.0,
                    },
                    Goal {
                        cell: (0, 2),
                        cost: 0.0,
                    },
                ],
            )
            .expect("path");
            assert_eq!(a, b);
        }
        let c = search(
            &g,
            (0, 0),
            &[
                Goal {
                    cell: (0, 2),
                    cost: 0.0,
                },
                Goal {
                    cell: (2, 0),
                    cost: 0.0,
                },
            ],
        )
        .expect("path");
        assert_eq!(a.cells, c.cells, "goal order does not matter");
    }

    proptest! {
        #[test]
        fn optimal_on_random_grids(
            cells in proptest::collection::vec(proptest::bool::weighted(0.7), 64),
            sx in 0i64..8, sy in 0i64..8, gx in 0i64..8, gy in 0i64..8, hx in 0i64..8, hy in 0i64..8, hc in 0.0f64..4.0,
        ) {
            let g = Bools { w: 8, h: 8, free: cells };
            let goals = [Goal { cell: (gx, gy), cost: 0.0 }, Goal { cell: (hx, hy), cost: hc }];
            let found = search(&g, (sx, sy), &goals);
            let best = dijkstra(&g, (sx, sy), &goals);
            match (found, best) {
                (Some(p), Some(b)) => {
                    prop_assert!((p.cost - b).abs() < 1e-9, "{} vs {}", p.cost, b);
                    prop_assert!(valid(&g, &p));
                    prop_assert_eq!(p.cells[0], (sx, sy));
                    prop_assert_eq!(*p.cells.last().unwrap_or(&(-1, -1)), goals[p.goal].cell);
                    prop_assert!((path_cost(&p) + goals[p.goal].cost - p.cost).abs() < 1e-9);
                }
                (None, None) => {}
                (a, b) => prop_assert!(false, "A* {:?} vs Dijkstra {:?}", a, b),
            }
        }
    }
}
