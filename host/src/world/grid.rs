//! Rasterizing the scene into the occupancy grid skills plan on.

use crate::scene::{Scene, WorldBox};
use homie_plugin_api::OccupancyGrid;

/// Grid cell size, m.
pub const RESOLUTION: f64 = 0.05;
/// Obstacles are rasterized when they reach below the robot's height plus this margin.
pub const HEIGHT_MARGIN: f64 = 0.05;

/// An empty grid covering the scene.
fn empty(scene: &Scene) -> OccupancyGrid {
    let width = (scene.size[0] / RESOLUTION).ceil() as usize;
    let height = (scene.size[1] / RESOLUTION).ceil() as usize;
    OccupancyGrid {
        origin: [0.0, 0.0],
        resolution: RESOLUTION,
        width,
        height,
        cells: vec![0; width * height],
    }
}

/// Marks every cell whose centre lies in the footprint of `b`, grown by half a cell, when the box
/// reaches down below `height` (the robot's height plus a margin).
pub fn mark_box(grid: &mut OccupancyGrid, b: &WorldBox, height: f64) {
    if b.center[2] - b.half[2] > height {
        return;
    }
    let reach = b.half[0].hypot(b.half[1]) + grid.resolution;
    let (x0, y0) = grid.cell_of([b.center[0] - reach, b.center[1] - reach]);
    let (x1, y1) = grid.cell_of([b.center[0] + reach, b.center[1] + reach]);
    let margin = grid.resolution / 2.0;
    for y in y0.max(0)..=y1.min(grid.height as i64 - 1) {
        for x in x0.max(0)..=x1.min(grid.width as i64 - 1) {
            if b.footprint_contains(grid.center_of(x, y), margin) {
                grid.cells[y as usize * grid.width + x as usize] = 1;
            }
        }
    }
}

/// Whether a base of radius `radius` centred at `p` fits: every cell whose centre lies within
/// the radius is free.
pub fn base_fits(grid: &OccupancyGrid, p: [f64; 2], radius: f64) -> bool {
    let steps = (radius / grid.resolution).ceil() as i64;
    let (cx, cy) = grid.cell_of(p);
    (-steps..=steps).all(|dy| {
        (-steps..=steps).all(|dx| {
            let c = grid.center_of(cx + dx, cy + dy);
            (c[0] - p[0]).hypot(c[1] - p[1]) > radius || !grid.is_occupied(cx + dx, cy + dy)
        })
    })
}

/// The grid of walls and static furniture parts (links are added per query, in their current
/// state).
pub fn static_grid(scene: &Scene, height: f64) -> OccupancyGrid {
    let mut grid = empty(scene);
    for wall in &scene.walls {
        mark_box(&mut grid, wall, height);
    }
    for furniture in &scene.furniture {
        for part in &furniture.parts {
            mark_box(&mut grid, &WorldBox::placed(&furniture.frame, part), height);
        }
    }
    grid
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(width: usize, height: usize) -> OccupancyGrid {
        OccupancyGrid {
            origin: [0.0, 0.0],
            resolution: 0.1,
            width,
            height,
            cells: vec![0; width * height],
        }
    }

    #[test]
    fn boxes_mark_their_footprint_only() {
        let mut g = grid(20, 20);
        mark_box(
            &mut g,
            &WorldBox {
                center: [1.0, 1.0, 0.5],
                yaw: 0.0,
                half: [0.2, 0.1, 0.5],
            },
            0.45,
        );
        assert!(g.is_occupied(10, 10));
        assert!(g.is_occupied(8, 10));
        assert!(!g.is_occupied(10, 13));
        assert!(!g.is_occupied(4, 4));
        let marked = g.cells.iter().filter(|c| **c != 0).count();
        assert!((15..=42).contains(&marked), "{marked}");
    }

    #[test]
    fn high_boxes_do_not_block_the_base() {
        let mut g = grid(20, 20);
        mark_box(
            &mut g,
            &WorldBox {
                center: [1.0, 1.0, 1.5],
                yaw: 0.0,
                half: [0.2, 0.2, 0.2],
            },
            0.45,
        );
        assert!(g.cells.iter().all(|c| *c == 0));
    }
}
