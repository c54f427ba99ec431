//! Building the simulated world: walls and hidden obstacles, rooms, furniture, a fridge with
//! shelves and a door, a counter with a drawer, surfaces and objects.

use super::{Sim, SimJoint, SimObject, SimStatic, SimSurface, Solid};
use crate::geom;
use homie_plugin_api::{JointKind, OccupancyGrid, TargetKind};

impl Sim {
    /// Marks the cells of `grid` that a rectangle (xy centre, yaw, half sizes) covers.
    pub(super) fn raster(grid: &mut OccupancyGrid, center: [f64; 2], yaw: f64, half: [f64; 2]) {
        for y in 0..grid.height {
            for x in 0..grid.width {
                let c = grid.center_of(x as i64, y as i64);
                let l = geom::to_box_frame(center, yaw, c);
                let r = grid.resolution * 0.5;
                if l[0].abs() <= half[0] + r * 0.999 && l[1].abs() <= half[1] + r * 0.999 {
                    grid.cells[y * grid.width + x] = 1;
                }
            }
        }
    }

    /// An obstacle rectangle (xy centre, yaw, half sizes) in the map and the world.
    pub fn add_wall(&mut self, center: [f64; 2], yaw: f64, half: [f64; 2]) {
        Self::raster(&mut self.map, center, yaw, half);
        Self::raster(&mut self.world, center, yaw, half);
    }

    /// An obstacle only in the world: the skills' map does not show it (the lidar does).
    pub fn add_hidden_obstacle(&mut self, center: [f64; 2], yaw: f64, half: [f64; 2]) {
        Self::raster(&mut self.world, center, yaw, half);
    }

    /// A room (navigation target only).
    pub fn add_room(&mut self, id: u32, name: &str, center: [f64; 2], half: [f64; 2]) {
        self.statics.push(SimStatic {
            id,
            name: name.into(),
            kind: TargetKind::Room,
            center: [center[0], center[1], 0.0],
            yaw: 0.0,
            half_extents: [half[0], half[1], 1.5],
        });
    }

    /// A solid box of furniture from the floor: in the map, the world and the solids, with a
    /// top surface (unlimited clearance) when `top` is set.
    pub fn add_furniture(
        &mut self,
        id: u32,
        name: &str,
        center: [f64; 3],
        yaw: f64,
        half: [f64; 3],
        top: bool,
    ) {
        self.add_wall([center[0], center[1]], yaw, [half[0], half[1]]);
        self.statics.push(SimStatic {
            id,
            name: name.into(),
            kind: TargetKind::Furniture,
            center,
            yaw,
            half_extents: half,
        });
        self.solids.push(Solid { center, yaw, half });
        if top {
            self.surfaces.push(SimSurface {
                owner: id,
                center: [center[0], center[1], center[2] + half[2]],
                yaw,
                half_size: [half[0], half[1]],
                inside: false,
                clearance: 2.0,
                moves_with: None,
            });
        }
    }

    /// A fridge: a hollow box `0.8 × 0.7 × 1.8` m centred at `center` (xy) with its front facing
    /// -y, shelves inside at the given heights (each with `clearance` above it), and a door
    /// hinged on the +x front edge (revolute about +z) with its handle near the free (-x) edge
    /// at `handle_z`. Returns the index of the first shelf surface.
    pub fn add_fridge(
        &mut self,
        id: u32,
        name: &str,
        center: [f64; 2],
        shelves: &[f64],
        clearance: f64,
        handle_z: f64,
    ) -> usize {
        let (hx, hy, hz) = (0.4, 0.35, 0.9);
        let c3 = [center[0], center[1], hz];
        self.add_wall(center, 0.0, [hx, hy]);
        let t = 0.03;
        // Back, sides, top, bottom.
        self.solids.push(Solid {
            center: [center[0], center[1] + hy - t, hz],
            yaw: 0.0,
            half: [hx, t, hz],
        });
        self.solids.push(Solid {
            center: [center[0] - hx + t, center[1], hz],
            yaw: 0.0,
            half: [t, hy, hz],
        });
        self.solids.push(Solid {
            center: [center[0] + hx - t, center[1], hz],
            yaw: 0.0,
            half: [t, hy, hz],
        });
        self.solids.push(Solid {
            center: [center[0], center[1], 2.0 * hz - t],
            yaw: 0.0,
            half: [hx, hy, t],
        });
        let first = self.surfaces.len();
        for &z in shelves {
            self.solids.push(Solid {
                center: [center[0], center[1], z - 0.015],
                yaw: 0.0,
                half: [hx - t, hy - t, 0.015],
            });
            self.surfaces.push(SimSurface {
                owner: id,
                center: [center[0], center[1] + 0.02, z],
                yaw: 0.0,
                half_size: [hx - 2.0 * t, hy - 2.0 * t - 0.02],
                inside: true,
                clearance,
                moves_with: None,
            });
        }
        let front = center[1] - hy;
        self.joints.push(SimJoint {
            id,
            name: name.into(),
            kind: JointKind::Revolute,
            anchor: [center[0] + hx - 0.02, front - 0.02, 0.0],
            axis: [0.0, 0.0, 1.0],
            position: 0.0,
            lower: 0.0,
            upper: 1.9,
            open_threshold: 1.22,
            closed_threshold: 0.1,
            handle_zero: [center[0] - hx + 0.1, front - 0.07, handle_z],
            box_center: c3,
            box_yaw: 0.0,
            half_extents: [hx, hy, hz],
            panel_edge_zero: Some([center[0] - hx, front - 0.02]),
            max_rate: 2.0,
        });
        first
    }

    /// A counter `[2 hx, 2 hy, height]` centred at `center` (xy) with its front facing -y and a
    /// drawer (prismatic along -y, travel 0.4 m) whose handle is at `drawer_z` on the front;
    /// the drawer has an inside surface 0.12 m below the handle. The counter gets a top surface.
    /// Returns the drawer surface's index.
    pub fn add_counter_with_drawer(
        &mut self,
        counter_id: u32,
        drawer_id: u32,
        center: [f64; 2],
        half: [f64; 2],
        height: f64,
        drawer_z: f64,
    ) -> usize {
        self.add_furniture(
            counter_id,
            "counter",
            [center[0], center[1], height / 2.0],
            0.0,
            [half[0], half[1], height / 2.0],
            true,
        );
        let front = center[1] - half[1];
        let s = self.surfaces.len();
        self.surfaces.push(SimSurface {
            owner: drawer_id,
            center: [center[0], front + 0.22, drawer_z - 0.12],
            yaw: 0.0,
            half_size: [0.22, 0.2],
            inside: true,
            clearance: 0.1,
            moves_with: Some(drawer_id),
        });
        // The drawer's volume inside the counter is not solid.
        let counter_solid = self.solids.len() - 1;
        let whole = self.solids[counter_solid].clone();
        let dz_top = drawer_z + 0.06;
        let dz_bottom = drawer_z - 0.14;
        self.solids[counter_solid] = Solid {
            center: [whole.center[0], whole.center[1], dz_bottom / 2.0],
            yaw: 0.0,
            half: [whole.half[0], whole.half[1], dz_bottom / 2.0],
        };
        self.solids.push(Solid {
            center: [whole.center[0], whole.center[1], (dz_top + height) / 2.0],
            yaw: 0.0,
            half: [whole.half[0], whole.half[1], (height - dz_top) / 2.0],
        });
        self.joints.push(SimJoint {
            id: drawer_id,
            name: "drawer".into(),
            kind: JointKind::Prismatic,
            anchor: [center[0], front, drawer_z],
            axis: [0.0, -1.0, 0.0],
            position: 0.0,
            lower: 0.0,
            upper: 0.4,
            open_threshold: 0.3,
            closed_threshold: 0.05,
            handle_zero: [center[0], front - 0.04, drawer_z],
            box_center: [center[0], front + 0.22, drawer_z - 0.05],
            box_yaw: 0.0,
            half_extents: [0.25, 0.22, 0.1],
            panel_edge_zero: None,
            max_rate: 1.0,
        });
        s
    }

    /// A surface owned by `owner`.
    pub fn add_surface(&mut self, surface: SimSurface) -> usize {
        self.surfaces.push(surface);
        self.surfaces.len() - 1
    }

    /// An object resting on surface `on` at `xy`, upright.
    pub fn add_object(&mut self, id: u32, name: &str, on: usize, xy: [f64; 2], half: [f64; 3]) {
        let z = self.surface_center(on)[2];
        self.objects.push(SimObject {
            id,
            name: name.into(),
            center: [xy[0], xy[1], z + half[2]],
            half_extents: half,
            yaw: 0.0,
            on: Some(on),
            rest_bottom: z,
            last_drop: None,
            held: None,
        });
    }

    /// A new object already in the gripper (see [`Sim::hold`]).
    pub fn add_held_object(&mut self, id: u32, name: &str, half: [f64; 3]) {
        self.objects.push(SimObject {
            id,
            name: name.into(),
            center: self.grasp_point(),
            half_extents: half,
            yaw: 0.0,
            on: None,
            rest_bottom: 0.0,
            last_drop: None,
            held: None,
        });
        self.hold(id);
    }
}
