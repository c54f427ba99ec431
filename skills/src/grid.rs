//! The occupancy grid inflated by the base radius plus a margin, with a Euclidean distance field
//! for clearance queries.
//!
//! Distances are measured from cell centres to the centres of occupied cells (cells outside the
//! grid count as occupied) by an exact two-pass squared distance transform; the clearance of a
//! cell subtracts half a cell so that it approximates the distance to the obstacle's surface.

use crate::astar::GridGraph;
use homie_plugin_api::OccupancyGrid;

/// A cell index `(x, y)`.
pub type Cell = (i64, i64);

/// An occupancy grid with its distance field, inflated by `radius`.
#[derive(Debug, Clone, PartialEq)]
pub struct InflatedGrid {
    origin: [f64; 2],
    resolution: f64,
    width: usize,
    height: usize,
    occupied: Vec<bool>,
    /// Distance from each cell centre to the nearest occupied cell centre, m.
    distance: Vec<f64>,
    radius: f64,
    /// Clearance below which a step costs extra (see [`InflatedGrid::penalty`]), m.
    comfort: f64,
}

/// Why a grid cannot be used.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GridError(pub String);

impl std::fmt::Display for GridError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl InflatedGrid {
    /// Builds the distance field of `map` and inflates it by `radius` (m). Fails on a grid whose
    /// cell count does not match its size or whose geometry is not finite and positive.
    pub fn new(map: &OccupancyGrid, radius: f64) -> Result<Self, GridError> {
        if !(map.resolution.is_finite() && map.resolution > 0.0) {
            return Err(GridError(format!("bad grid resolution {}", map.resolution)));
        }
        if !(map.origin[0].is_finite() && map.origin[1].is_finite()) {
            return Err(GridError("grid origin is not finite".into()));
        }
        if map.width == 0 || map.height == 0 || map.cells.len() != map.width * map.height {
            return Err(GridError(format!(
                "grid of {}x{} cells has {} values",
                map.width,
                map.height,
                map.cells.len()
            )));
        }
        if !radius.is_finite() || radius < 0.0 {
            return Err(GridError(format!("bad inflation radius {radius}")));
        }
        let occupied: Vec<bool> = map.cells.iter().map(|&c| c != 0).collect();
        let mut grid = InflatedGrid {
            origin: map.origin,
            resolution: map.resolution,
            width: map.width,
            height: map.height,
            occupied,
            distance: Vec::new(),
            radius,
            comfort: 0.25,
        };
        grid.recompute();
        Ok(grid)
    }

    /// A copy with the cells containing the given world points marked occupied (e.g. obstacles
    /// seen by the lidar), re-inflated.
    pub fn with_obstacles(&self, points: &[[f64; 2]]) -> Self {
        let mut g = self.clone();
        for &p in points {
            let (x, y) = g.cell_of(p);
            if let Some(i) = g.index(x, y) {
                g.occupied[i] = true;
            }
        }
        g.recompute();
        g
    }

    /// The same distance field with another inflation radius.
    pub fn with_radius(&self, radius: f64) -> Self {
        InflatedGrid {
            radius,
            ..self.clone()
        }
    }

    /// Sets the clearance (beyond the inflation radius) under which steps are penalised.
    pub fn with_comfort(mut self, comfort: f64) -> Self {
        self.comfort = comfort.max(0.0);
        self
    }

    fn recompute(&mut self) {
        // Pad with one ring of occupied cells: outside the grid counts as occupied.
        let (w, h) = (self.width + 2, self.height + 2);
        let inf = ((w * w + h * h) as f64) * 4.0;
        let mut f = vec![inf; w * h];
        for y in 0..h {
            for x in 0..w {
                let inside = x >= 1 && y >= 1 && x <= self.width && y <= self.height;
                if !inside || self.occupied[(y - 1) * self.width + (x - 1)] {
                    f[y * w + x] = 0.0;
                }
            }
        }
        // Columns, then rows (Felzenszwalb & Huttenlocher).
        let mut col = vec![0.0; h];
        let mut out = vec![0.0; w.max(h)];
        for x in 0..w {
            for y in 0..h {
                col[y] = f[y * w + x];
            }
            edt_1d(&col, &mut out[..h]);
            for y in 0..h {
                f[y * w + x] = out[y];
            }
        }
        let mut row = vec![0.0; w];
        for y in 0..h {
            row.copy_from_slice(&f[y * w..(y + 1) * w]);
            edt_1d(&row, &mut out[..w]);
            f[y * w..(y + 1) * w].copy_from_slice(&out[..w]);
        }
        self.distance = (0..self.height)
            .flat_map(|y| (0..self.width).map(move |x| (x, y)))
            .map(|(x, y)| f[(y + 1) * w + (x + 1)].sqrt() * self.resolution)
            .collect();
    }

    fn index(&self, x: i64, y: i64) -> Option<usize> {
        (x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height)
            .then(|| y as usize * self.width + x as usize)
    }

    /// Inflation radius, m.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Cell size, m.
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// Cells along x and y.
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// The cell containing world point `p` (non-finite input maps outside the grid).
    pub fn cell_of(&self, p: [f64; 2]) -> Cell {
        let fx = ((p[0] - self.origin[0]) / self.resolution).floor();
        let fy = ((p[1] - self.origin[1]) / self.resolution).floor();
        let clamp = |v: f64| {
            if v.is_finite() {
                v.clamp(-1e9, 1e9) as i64
            } else {
                -1
            }
        };
        (clamp(fx), clamp(fy))
    }

    /// World centre of cell `c`.
    pub fn center_of(&self, c: Cell) -> [f64; 2] {
        [
            self.origin[0] + (c.0 as f64 + 0.5) * self.resolution,
            self.origin[1] + (c.1 as f64 + 0.5) * self.resolution,
        ]
    }

    /// Whether the cell is occupied in the raw (not inflated) grid; outside counts as occupied.
    pub fn is_occupied(&self, c: Cell) -> bool {
        self.index(c.0, c.1).is_none_or(|i| self.occupied[i])
    }

    /// Approximate distance from the cell centre to the nearest obstacle surface, m (0 for
    /// occupied or outside cells).
    pub fn clearance(&self, c: Cell) -> f64 {
        match self.index(c.0, c.1) {
            Some(i) if !self.occupied[i] => (self.distance[i] - 0.5 * self.resolution).max(0.0),
            _ => 0.0,
        }
    }

    /// Clearance of the cell containing world point `p`.
    pub fn clearance_at(&self, p: [f64; 2]) -> f64 {
        self.clearance(self.cell_of(p))
    }

    /// Whether the base centre may stand in cell `c`: inside, free and at least the inflation
    /// radius from every obstacle.
    pub fn free(&self, c: Cell) -> bool {
        self.index(c.0, c.1).is_some() && self.clearance(c) >= self.radius
    }

    /// Whether the segment from `a` to `b` stays in free cells (sampled at a quarter cell).
    pub fn segment_free(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        self.segment_clearance(a, b) >= self.radius
    }

    /// The smallest clearance along the segment from `a` to `b`.
    pub fn segment_clearance(&self, a: [f64; 2], b: [f64; 2]) -> f64 {
        let len = crate::geom::dist2(a, b);
        if !len.is_finite() {
            return 0.0;
        }
        let n = ((len / (0.25 * self.resolution)).ceil() as usize).clamp(1, 100_000);
        (0..=n)
            .map(|i| {
                let t = i as f64 / n as f64;
                self.clearance_at([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])])
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// A path through `points` shortened by line of sight: from each kept point straight to
    /// the farthest later one the segment to which stays free. The first point (where the base
    /// stands, perhaps in inflated space) keeps its first segment as planned.
    pub fn shortcut(&self, points: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
        if points.len() <= 2 {
            return points;
        }
        let mut out = vec![points[0], points[1]];
        let mut i = 1;
        while i < points.len() - 1 {
            let mut j = points.len() - 1;
            while j > i + 1 && !self.segment_free(points[i], points[j]) {
                j -= 1;
            }
            out.push(points[j]);
            i = j;
        }
        out.dedup_by(|a, b| crate::geom::dist2(*a, *b) < 1e-9);
        out
    }

    /// The free cell nearest to `c` (Euclidean, ties to the smaller cell), found breadth-first
    /// through cells that are not occupied in the raw grid (so never across a wall), searching
    /// at most `max_cells` cells.
    pub fn nearest_free(&self, c: Cell, max_cells: usize) -> Option<Cell> {
        if self.free(c) {
            return Some(c);
        }
        let mut seen = std::collections::HashSet::new();
        let mut queue = std::collections::VecDeque::new();
        let mut best: Option<(f64, Cell)> = None;
        seen.insert(c);
        queue.push_back((c, 0usize));
        while let Some((cell, ring)) = queue.pop_front() {
            // A cell `ring` steps away is at least `ring` cells away.
            if best.is_some_and(|(bd, _)| ring as f64 > bd) || seen.len() > max_cells {
                break;
            }
            if self.free(cell) {
                let d = ((cell.0 - c.0) as f64).hypot((cell.1 - c.1) as f64);
                if best
                    .is_none_or(|(bd, bc)| d < bd - 1e-12 || (d - bd).abs() <= 1e-12 && cell < bc)
                {
                    best = Some((d, cell));
                }
                continue;
            }
            for (dx, dy) in NEIGHBOURS {
                let n = (cell.0 + dx, cell.1 + dy);
                if !self.is_occupied(n) && seen.insert(n) {
                    queue.push_back((n, ring + 1));
                }
            }
        }
        best.map(|(_, cell)| cell)
    }
}

/// The 8 neighbour offsets, in a fixed order.
pub const NEIGHBOURS: [(i64, i64); 8] = [
    (1, 0),
    (0, 1),
    (-1, 0),
    (0, -1),
    (1, 1),
    (-1, 1),
    (-1, -1),
    (1, -1),
];

impl GridGraph for InflatedGrid {
    fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    fn passable(&self, c: Cell) -> bool {
        self.free(c)
    }

    /// Extra cost per unit step near obstacles: grows linearly from 0 at `radius + comfort` to 1
    /// at `radius`, so paths keep away from walls where there is room.
    fn penalty(&self, c: Cell) -> f64 {
        if self.comfort <= 0.0 {
            return 0.0;
        }
        let excess = self.clearance(c) - self.radius;
        ((self.comfort - excess) / self.comfort).clamp(0.0, 1.0)
    }
}

/// One-dimensional squared Euclidean distance transform of the sampled function `f`
/// (lower envelope of parabolas; all values finite).
fn edt_1d(f: &[f64], d: &mut [f64]) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let mut v = vec![0usize; n];
    let mut z = vec![0.0f64; n + 1];
    let mut k = 0usize;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    let meet = |q: usize, p: usize| {
        ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * (q as f64 - p as f64))
    };
    for q in 1..n {
        let mut s = meet(q, v[k]);
        while k > 0 && s <= z[k] {
            k -= 1;
            s = meet(q, v[k]);
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f64::INFINITY;
    }
    k = 0;
    for (q, out) in d.iter_mut().enumerate().take(n) {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let dq = q as f64 - v[k] as f64;
        *out = dq * dq + f[v[k]];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    pub(crate) fn grid(
        width: usize,
        height: usize,
        res: f64,
        occupied: &[(usize, usize)],
    ) -> OccupancyGrid {
        let mut cells = vec![0u8; width * height];
        for &(x, y) in occupied {
            cells[y * width + x] = 1;
        }
        OccupancyGrid {
            origin: [0.0, 0.0],
            resolution: res,
            width,
            height,
            cells,
        }
    }

    #[test]
    fn distance_field_matches_brute_force() {
        let map = grid(12, 9, 0.1, &[(3, 4), (8, 1), (8, 2), (5, 7)]);
        let g = InflatedGrid::new(&map, 0.0).expect("grid");
        for y in 0..9i64 {
            for x in 0..12i64 {
                let mut best = f64::INFINITY;
                for oy in -1..=9i64 {
                    for ox in -1..=12i64 {
                        if map.is_occupied(ox, oy) {
                            best = best.min(((x - ox) as f64).hypot((y - oy) as f64) * 0.1);
                        }
                    }
                }
                let i = y as usize * 12 + x as usize;
                assert!(
                    (g.distance[i] - best).abs() < 1e-9,
                    "cell ({x},{y}): {} vs {best}",
                    g.distance[i]
                );
            }
        }
    }

    #[test]
    fn inflation_blocks_cells_within_the_radius() {
        // 2 m x 2 m room at 0.05 m, one occupied cell in the middle.
        let map = grid(40, 40, 0.05, &[(20, 20)]);
        let g = InflatedGrid::new(&map, 0.35).expect("grid");
        // Clearance of a cell k cells away along x: k*0.05 - 0.025.
        assert!(!g.free((27, 20)), "0.325 m from the obstacle surface");
        assert!(g.free((28, 20)), "0.375 m from the obstacle surface");
        assert!(!g.free((25, 25)), "diagonal 0.329 m");
        assert!(g.free((26, 26)));
        // Near the border (outside counts as occupied).
        assert!(!g.free((3, 20)));
        assert!(g.free((7, 20)));
        assert!(g.is_occupied((20, 20)) && !g.is_occupied((21, 20)));
        assert!(g.is_occupied((-1, 0)) && !g.free((40, 3)));
        assert!((g.clearance((30, 20)) - 0.475).abs() < 1e-9);
    }

    #[test]
    fn lidar_obstacles_reinflate() {
        let map = grid(40, 40, 0.05, &[]);
        let g = InflatedGrid::new(&map, 0.2).expect("grid");
        assert!(g.free((20, 20)));
        let g2 = g.with_obstacles(&[[1.0, 1.1]]);
        assert!(!g2.free((20, 20)));
        assert!(g.free((20, 20)), "original unchanged");
    }

    #[test]
    fn nearest_free_cell_escapes_inflation() {
        let map = grid(40, 40, 0.05, &[(20, 20)]);
        let g = InflatedGrid::new(&map, 0.35).expect("grid");
        let c = g.nearest_free((21, 20), 10_000).expect("free cell");
        assert!(g.free(c));
        let d = |a: Cell| ((a.0 - 21) as f64).hypot((a.1 - 20) as f64);
        // No free cell is nearer (brute force).
        for y in 0..40 {
            for x in 0..40 {
                if g.free((x, y)) {
                    assert!(d((x, y)) >= d(c) - 1e-12, "({x},{y}) is nearer than {c:?}");
                }
            }
        }
        assert!(d(c) <= 7.0);
        assert_eq!(g.nearest_free((30, 30), 10), Some((30, 30)));
    }

    #[test]
    fn bad_grids_are_rejected() {
        let mut map = grid(4, 4, 0.1, &[]);
        map.cells.pop();
        assert!(InflatedGrid::new(&map, 0.1).is_err());
        let mut map = grid(4, 4, 0.1, &[]);
        map.resolution = f64::NAN;
        assert!(InflatedGrid::new(&map, 0.1).is_err());
    }

    #[test]
    fn segment_check_sees_thin_walls() {
        let occ: Vec<(usize, usize)> = (0..30).map(|y| (20, y)).collect();
        let map = grid(40, 40, 0.05, &occ);
        let g = InflatedGrid::new(&map, 0.1).expect("grid");
        assert!(!g.segment_free([0.5, 0.5], [1.5, 0.5]));
        assert!(g.segment_free([0.5, 1.8], [1.5, 1.8]));
    }

    proptest! {
        #[test]
        fn edt_equals_brute_force(cells in proptest::collection::vec(0u8..2, 64)) {
            let occupied: Vec<(usize, usize)> = cells.iter().enumerate().filter(|(_, c)| **c == 1).map(|(i, _)| (i % 8, i / 8)).collect();
            let map = grid(8, 8, 1.0, &occupied);
            let g = InflatedGrid::new(&map, 0.0).expect("grid");
            for y in 0..8i64 {
                for x in 0..8i64 {
                    let mut best = f64::INFINITY;
                    for oy in -1..=8i64 {
                        for ox in -1..=8i64 {
                            if map.is_occupied(ox, oy) {
                                best = best.min(((x - ox) as f64).hypot((y - oy) as f64));
                            }
                        }
                    }
                    prop_assert!((g.distance[y as usize * 8 + x as usize] - best).abs() < 1e-9);
                }
            }
        }
    }
}
