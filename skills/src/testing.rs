//! A small kinematic test simulator standing in for the host's world, so the skills can be
//! tested without rapier.
//!
//! It integrates the base as a unicycle at the control rate (four sub-steps per tick; a
//! sub-step that would bring the base circle into an occupied cell or a door panel is rejected,
//! rotation alone still allowed), moves the arm towards position targets at the joints' speed
//! limits, computes the grasp point by [`ArmSpec::points`], implements the magic grasp (on
//! Close, an object whose box is within the grasp radius of the grasp point is held rigidly in a
//! frame that turns with the gripper's yaw, or also with its pitch when [`Sim::held_pitches`]
//! is set; else a handle within the radius is grasped and the joint follows the projection of
//! the grasp point onto its path with a first-order lag, like a stiff spring with damping, and
//! the hold is lost beyond the radius), drops released objects onto the highest surface below
//! them, ray-casts a planar lidar against the grid and the door panels, and produces
//! [`SkillObservation`]s. [`run`] drives one attempt; [`Sim::reset_arm`] is the host's return
//! to rest between attempts. The simulator keeps statistics the tests assert on: arm points
//! inside solid boxes, rejected base motions, lost holds, released objects' drop heights, and
//! the grasp point's and base's paths. Its `*_success` methods judge like the host.
//!
//! Simplifications: the world map given to skills may differ from the one the base collides
//! with (hidden obstacles); articulated parts below the base's height (drawers) are not
//! obstacles to the base; released objects settle instantly.

use crate::geom::{self, dist3, link_rotation, move_toward, wrap_angle};
use homie_plugin_api::kinematics::{ARM_DOF, ArmSpec, base_to_world};
use homie_plugin_api::{
    Action, ArmCommand, GripperCommand, GripperState, JointInfo, JointKind, Lidar, OccupancyGrid,
    RobotSpec, Skill, SkillCommand, SkillObservation, SkillRequest, SkillStatus, Surface,
    TargetInfo, TargetKind, TargetState,
};
use nalgebra::Vector3;

const DT: f64 = 1.0 / homie_plugin_api::CONTROL_HZ as f64;
const SUBSTEPS: usize = 4;

/// A small dynamic object.
#[derive(Debug, Clone, PartialEq)]
pub struct SimObject {
    /// Id.
    pub id: u32,
    /// Name.
    pub name: String,
    /// Centre of its box.
    pub center: [f64; 3],
    /// Half extents.
    pub half_extents: [f64; 3],
    /// Yaw.
    pub yaw: f64,
    /// Index of the surface it rests on.
    pub on: Option<usize>,
    /// Bottom height where it last rested.
    pub rest_bottom: f64,
    /// Height its bottom fell when last released, m.
    pub last_drop: Option<f64>,
    held: Option<(Vector3<f64>, f64)>,
}

/// A surface objects can rest on.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSurface {
    /// Id of the furniture (or articulated part) it belongs to.
    pub owner: u32,
    /// Centre with the owning joint at position 0.
    pub center: [f64; 3],
    /// Yaw.
    pub yaw: f64,
    /// Half sizes.
    pub half_size: [f64; 2],
    /// Inside a container.
    pub inside: bool,
    /// Free height above.
    pub clearance: f64,
    /// A prismatic joint (id) it slides with.
    pub moves_with: Option<u32>,
}

/// An articulated part: a door or a drawer.
#[derive(Debug, Clone, PartialEq)]
pub struct SimJoint {
    /// Id of the articulated target.
    pub id: u32,
    /// Name.
    pub name: String,
    /// Hinge or slide.
    pub kind: JointKind,
    /// Point on the axis / slide origin.
    pub anchor: [f64; 3],
    /// Unit axis.
    pub axis: [f64; 3],
    /// Current position.
    pub position: f64,
    /// Lower limit.
    pub lower: f64,
    /// Upper limit.
    pub upper: f64,
    /// Open threshold.
    pub open_threshold: f64,
    /// Closed threshold.
    pub closed_threshold: f64,
    /// Handle at joint position 0.
    pub handle_zero: [f64; 3],
    /// Bounding box centre of the whole furniture.
    pub box_center: [f64; 3],
    /// Its yaw.
    pub box_yaw: f64,
    /// Its half extents.
    pub half_extents: [f64; 3],
    /// Free edge of a door panel (xy) at position 0: the panel from the hinge to it is an obstacle.
    pub panel_edge_zero: Option<[f64; 2]>,
    /// Largest joint speed the grasped handle can impose.
    pub max_rate: f64,
}

impl SimJoint {
    /// A point rigidly attached to the moving part, at the current position, given where it is
    /// at position 0.
    pub fn moved(&self, p_zero: [f64; 3]) -> [f64; 3] {
        match self.kind {
            JointKind::Revolute => {
                geom::rotate_about(p_zero, self.anchor, self.axis, self.position)
            }
            JointKind::Prismatic => [
                p_zero[0] + self.axis[0] * self.position,
                p_zero[1] + self.axis[1] * self.position,
                p_zero[2] + self.axis[2] * self.position,
            ],
        }
    }

    /// Current handle position.
    pub fn handle(&self) -> [f64; 3] {
        self.moved(self.handle_zero)
    }

    /// Door panel segment at position `pos`.
    fn panel_at(&self, pos: f64) -> Option<([f64; 2], [f64; 2])> {
        let e = self.panel_edge_zero?;
        let p = geom::rotate_about([e[0], e[1], self.anchor[2]], self.anchor, self.axis, pos);
        Some(([self.anchor[0], self.anchor[1]], [p[0], p[1]]))
    }

    /// Joint position that brings the handle closest to `p`, clamped into the limits.
    fn project(&self, p: [f64; 3]) -> f64 {
        let pos = match self.kind {
            JointKind::Revolute => {
                let r0 = geom::perpendicular(sub(self.handle_zero, self.anchor), self.axis);
                let r = geom::perpendicular(sub(p, self.anchor), self.axis);
                let c = geom::cross(r0, r);
                let s = c[0] * self.axis[0] + c[1] * self.axis[1] + c[2] * self.axis[2];
                s.atan2(dot(r0, r))
            }
            JointKind::Prismatic => dot(sub(p, self.handle_zero), self.axis),
        };
        pos.clamp(self.lower, self.upper)
    }
}

/// A solid box the arm must not enter (table bodies, fridge walls and shelves).
#[derive(Debug, Clone, PartialEq)]
pub struct Solid {
    /// Centre.
    pub center: [f64; 3],
    /// Yaw.
    pub yaw: f64,
    /// Half extents.
    pub half: [f64; 3],
}

impl Solid {
    fn contains(&self, p: [f64; 3], shrink: f64) -> bool {
        let l = geom::to_box_frame([self.center[0], self.center[1]], self.yaw, [p[0], p[1]]);
        l[0].abs() < self.half[0] - shrink
            && l[1].abs() < self.half[1] - shrink
            && (p[2] - self.center[2]).abs() < self.half[2] - shrink
    }
}

/// A static target: a piece of furniture or a room.
#[derive(Debug, Clone, PartialEq)]
pub struct SimStatic {
    /// Id.
    pub id: u32,
    /// Name.
    pub name: String,
    /// Furniture or room.
    pub kind: TargetKind,
    /// Centre.
    pub center: [f64; 3],
    /// Yaw.
    pub yaw: f64,
    /// Half extents.
    pub half_extents: [f64; 3],
}

/// The simulated world.
#[derive(Debug, Clone)]
pub struct Sim {
    /// The robot.
    pub robot: RobotSpec,
    /// The static map given to skills.
    pub map: OccupancyGrid,
    /// The grid the base collides with and the lidar sees (the map plus hidden obstacles).
    pub world: OccupancyGrid,
    /// Base pose.
    pub base: [f64; 3],
    /// Achieved base velocity.
    pub base_velocity: [f64; 2],
    /// Arm joints.
    pub arm: [f64; ARM_DOF],
    /// Gripper.
    pub gripper: GripperState,
    /// Small objects.
    pub objects: Vec<SimObject>,
    /// Surfaces.
    pub surfaces: Vec<SimSurface>,
    /// Doors and drawers.
    pub joints: Vec<SimJoint>,
    /// Furniture and rooms.
    pub statics: Vec<SimStatic>,
    /// Solid boxes for arm-collision accounting.
    pub solids: Vec<Solid>,
    /// Control ticks since the last observation reset.
    pub tick: u32,
    /// Lidar beams over 360°.
    pub lidar_beams: usize,
    /// Lidar range.
    pub lidar_range: f64,
    /// Ticks in which a point of the arm (or a held object's centre) was inside a solid.
    pub arm_collisions: u32,
    /// The first such point.
    pub first_arm_collision: Option<[f64; 3]>,
    /// Base sub-steps rejected for collision.
    pub base_collisions: u32,
    /// Holds lost because the grasp point went too far from the handle.
    pub lost_holds: u32,
    /// Grasp point per tick.
    pub trace: Vec<[f64; 3]>,
    /// Base pose per tick.
    pub base_trace: Vec<[f64; 3]>,
    /// Whether a held object also pitches with the gripper (default: it only turns with the
    /// gripper's yaw, keeping its orientation otherwise, like the host's magic grasp).
    pub held_pitches: bool,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn seg_point_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    geom::dist2(p, crate::follow::closest_on_segment(p, a, b))
}

impl Sim {
    /// An empty rectangular room `size_x` × `size_y` m (origin at its corner) with walls one
    /// cell thick, the robot at `base` with its arm at rest.
    pub fn new(robot: RobotSpec, size: [f64; 2], resolution: f64, base: [f64; 3]) -> Self {
        let width = (size[0] / resolution).round() as usize;
        let height = (size[1] / resolution).round() as usize;
        let mut cells = vec![0u8; width * height];
        for y in 0..height {
            for x in 0..width {
                if x == 0 || y == 0 || x == width - 1 || y == height - 1 {
                    cells[y * width + x] = 1;
                }
            }
        }
        let map = OccupancyGrid {
            origin: [0.0, 0.0],
            resolution,
            width,
            height,
            cells,
        };
        let rest = robot.arm.rest;
        Sim {
            robot,
            world: map.clone(),
            map,
            base,
            base_velocity: [0.0, 0.0],
            arm: rest,
            gripper: GripperState {
                closed: false,
                holding: None,
                handle: None,
            },
            objects: vec![],
            surfaces: vec![],
            joints: vec![],
            statics: vec![],
            solids: vec![],
            tick: 0,
            lidar_beams: 180,
            lidar_range: 6.0,
            arm_collisions: 0,
            first_arm_collision: None,
            base_collisions: 0,
            lost_holds: 0,
            trace: vec![],
            base_trace: vec![],
            held_pitches: false,
        }
    }

    fn raster(grid: &mut OccupancyGrid, center: [f64; 2], yaw: f64, half: [f64; 2]) {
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

    /// Puts object `id` into the gripper as a top-down pick would have left it (its top just
    /// below the grasp point), with the arm wherever it is.
    pub fn hold(&mut self, id: u32) {
        let (yaw, _) = self.gripper_yaw_pitch();
        let rot = self.held_frame();
        if let Some(o) = self.objects.iter_mut().find(|o| o.id == id) {
            let off = Vector3::new(0.0, 0.0, -(o.half_extents[2] + 0.02));
            o.held = Some((rot.inverse() * off, wrap_angle(o.yaw - yaw)));
            o.on = None;
            self.gripper.holding = Some(id);
            self.gripper.closed = true;
        }
        self.update_held();
    }

    /// Current centre of a surface.
    pub fn surface_center(&self, i: usize) -> [f64; 3] {
        let s = &self.surfaces[i];
        match s
            .moves_with
            .and_then(|id| self.joints.iter().find(|j| j.id == id))
        {
            Some(j) => j.moved(s.center),
            None => s.center,
        }
    }

    /// The joint with this id.
    pub fn joint(&self, id: u32) -> Option<&SimJoint> {
        self.joints.iter().find(|j| j.id == id)
    }

    /// Sets a joint's position (e.g. a door already open), moving what rests in a drawer.
    pub fn set_joint(&mut self, id: u32, position: f64) {
        let Some(k) = self.joints.iter().position(|j| j.id == id) else {
            return;
        };
        self.move_joint(k, position);
    }

    fn move_joint(&mut self, k: usize, position: f64) {
        let old = self.joints[k].position;
        let new = position.clamp(self.joints[k].lower, self.joints[k].upper);
        self.joints[k].position = new;
        if self.joints[k].kind == JointKind::Prismatic {
            let id = self.joints[k].id;
            let axis = self.joints[k].axis;
            let d = new - old;
            for o in &mut self.objects {
                if o.held.is_none()
                    && o.on
                        .is_some_and(|s| self.surfaces[s].moves_with == Some(id))
                {
                    for (c, a) in o.center.iter_mut().zip(axis) {
                        *c += a * d;
                    }
                }
            }
        }
    }

    /// The object with this id.
    pub fn object(&self, id: u32) -> Option<&SimObject> {
        self.objects.iter().find(|o| o.id == id)
    }

    /// The map as the host would send it now: static scene plus door panels in their current
    /// state.
    pub fn map_now(&self) -> OccupancyGrid {
        let mut map = self.map.clone();
        for j in &self.joints {
            if let Some((a, b)) = j.panel_at(j.position) {
                let c = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
                let yaw = (b[1] - a[1]).atan2(b[0] - a[0]);
                let half = [geom::dist2(a, b) / 2.0, 0.02];
                Self::raster(&mut map, c, yaw, half);
            }
        }
        map
    }

    fn surface_info(&self, i: usize) -> Surface {
        let s = &self.surfaces[i];
        let occupied = self
            .objects
            .iter()
            .filter(|o| o.held.is_none() && o.on == Some(i))
            .map(|o| {
                [
                    o.center[0],
                    o.center[1],
                    o.half_extents[0].hypot(o.half_extents[1]),
                ]
            })
            .collect();
        Surface {
            center: self.surface_center(i),
            yaw: s.yaw,
            half_size: s.half_size,
            inside: s.inside,
            closed: s.inside
                && self
                    .joints
                    .iter()
                    .find(|j| j.id == s.owner || Some(j.id) == s.moves_with)
                    .is_some_and(|j| j.position < j.open_threshold),
            clearance: s.clearance,
            occupied,
        }
    }

    /// What the host would tell a skill about entity `id`.
    pub fn target_info(&self, id: u32) -> Option<TargetInfo> {
        if let Some(o) = self.object(id) {
            return Some(TargetInfo {
                id,
                name: o.name.clone(),
                kind: TargetKind::Object,
                position: o.center,
                yaw: o.yaw,
                half_extents: o.half_extents,
                joint: None,
                surfaces: vec![],
                support: o
                    .on
                    .filter(|_| o.held.is_none())
                    .map(|s| self.surface_info(s)),
            });
        }
        let surfaces: Vec<Surface> = (0..self.surfaces.len())
            .filter(|&i| self.surfaces[i].owner == id)
            .map(|i| self.surface_info(i))
            .collect();
        if let Some(j) = self.joint(id) {
            let joint = JointInfo {
                kind: j.kind,
                anchor: j.anchor,
                axis: j.axis,
                position: j.position,
                lower: j.lower,
                upper: j.upper,
                open_threshold: j.open_threshold,
                closed_threshold: j.closed_threshold,
                handle: j.handle(),
            };
            // A drawer's box moves with it.
            let position = match j.kind {
                JointKind::Prismatic => j.moved(j.box_center),
                JointKind::Revolute => j.box_center,
            };
            return Some(TargetInfo {
                id,
                name: j.name.clone(),
                kind: TargetKind::Furniture,
                position,
                yaw: j.box_yaw,
                half_extents: j.half_extents,
                joint: Some(joint),
                surfaces,
                support: None,
            });
        }
        let s = self.statics.iter().find(|s| s.id == id)?;
        Some(TargetInfo {
            id,
            name: s.name.clone(),
            kind: s.kind,
            position: s.center,
            yaw: s.yaw,
            half_extents: s.half_extents,
            joint: None,
            surfaces,
            support: None,
        })
    }

    /// A request for `action` on `target` (and `place` for Put).
    pub fn request(
        &self,
        action: Action,
        target: u32,
        place: Option<u32>,
        budget_ticks: u32,
    ) -> Option<SkillRequest> {
        Some(SkillRequest {
            action,
            target: self.target_info(target)?,
            place: match place {
                Some(p) => Some(self.target_info(p)?),
                None => None,
            },
            robot: self.robot.clone(),
            map: self.map_now(),
            budget_ticks,
            attempt: 1,
            seed: 7,
        })
    }

    fn state_of(&self, id: u32) -> TargetState {
        if let Some(o) = self.object(id) {
            return TargetState {
                position: o.center,
                yaw: o.yaw,
                joint_position: None,
                handle: None,
            };
        }
        if let Some(j) = self.joint(id) {
            let position = match j.kind {
                JointKind::Prismatic => j.moved(j.box_center),
                JointKind::Revolute => j.box_center,
            };
            return TargetState {
                position,
                yaw: j.box_yaw,
                joint_position: Some(j.position),
                handle: Some(j.handle()),
            };
        }
        let s = self.statics.iter().find(|s| s.id == id);
        TargetState {
            position: s.map_or([0.0; 3], |s| s.center),
            yaw: s.map_or(0.0, |s| s.yaw),
            joint_position: None,
            handle: None,
        }
    }

    /// The grasp point in the world.
    pub fn grasp_point(&self) -> [f64; 3] {
        base_to_world(self.base, self.robot.arm.forward(&self.arm))
    }

    fn gripper_yaw_pitch(&self) -> (f64, f64) {
        (
            self.base[2] + self.arm[1],
            self.arm[2] + self.arm[3] + self.arm[4],
        )
    }

    /// The frame held objects are fixed in: turned by the gripper's yaw, and also by its pitch
    /// when [`Sim::held_pitches`] is set.
    fn held_frame(&self) -> nalgebra::Rotation3<f64> {
        let (yaw, pitch) = self.gripper_yaw_pitch();
        link_rotation(yaw, if self.held_pitches { pitch } else { 0.0 })
    }

    /// The observation for a skill acting on `target` (and `place`).
    pub fn observe(&self, target: u32, place: Option<u32>) -> SkillObservation {
        SkillObservation {
            tick: self.tick,
            base: self.base,
            base_velocity: self.base_velocity,
            arm: self.arm,
            grasp_point: self.grasp_point(),
            gripper: self.gripper,
            target: self.state_of(target),
            place: place.map(|p| self.state_of(p)),
            lidar: self.lidar(),
        }
    }

    /// Whether the base circle at `pose` overlaps an occupied world cell or a door panel.
    pub fn base_collides(&self, pose: [f64; 3]) -> bool {
        let r = self.robot.base_radius;
        let g = &self.world;
        let (x0, y0) = g.cell_of([pose[0] - r, pose[1] - r]);
        let (x1, y1) = g.cell_of([pose[0] + r, pose[1] + r]);
        for y in y0..=y1 {
            for x in x0..=x1 {
                if g.is_occupied(x, y) {
                    let c = g.center_of(x, y);
                    let h = g.resolution / 2.0;
                    let dx = ((pose[0] - c[0]).abs() - h).max(0.0);
                    let dy = ((pose[1] - c[1]).abs() - h).max(0.0);
                    if dx.hypot(dy) < r {
                        return true;
                    }
                }
            }
        }
        self.joints.iter().any(|j| {
            j.panel_at(j.position)
                .is_some_and(|(a, b)| seg_point_distance([pose[0], pose[1]], a, b) < r)
        })
    }

    /// A planar scan from the base centre.
    pub fn lidar(&self) -> Lidar {
        let n = self.lidar_beams.max(1);
        let inc = 2.0 * std::f64::consts::PI / n as f64;
        let angle_min = -std::f64::consts::PI;
        let panels: Vec<([f64; 2], [f64; 2])> = self
            .joints
            .iter()
            .filter_map(|j| j.panel_at(j.position))
            .collect();
        let ranges = (0..n)
            .map(|i| {
                let a = self.base[2] + angle_min + i as f64 * inc;
                let d = [a.cos(), a.sin()];
                let mut r = self.ray_grid([self.base[0], self.base[1]], d);
                for &(p, q) in &panels {
                    if let Some(t) = ray_segment([self.base[0], self.base[1]], d, p, q) {
                        r = r.min(t);
                    }
                }
                r.min(self.lidar_range)
            })
            .collect();
        Lidar {
            angle_min,
            angle_increment: inc,
            max_range: self.lidar_range,
            ranges,
        }
    }

    /// Distance along a ray to the first occupied world cell (grid traversal).
    fn ray_grid(&self, o: [f64; 2], d: [f64; 2]) -> f64 {
        let g = &self.world;
        let res = g.resolution;
        let (mut cx, mut cy) = g.cell_of(o);
        if g.is_occupied(cx, cy) {
            return 0.0;
        }
        let step_x = if d[0] > 0.0 { 1 } else { -1 };
        let step_y = if d[1] > 0.0 { 1 } else { -1 };
        let next_bound = |c: i64, step: i64, origin: f64| {
            origin + (c + if step > 0 { 1 } else { 0 }) as f64 * res
        };
        let mut t_max_x = if d[0].abs() < 1e-12 {
            f64::INFINITY
        } else {
            (next_bound(cx, step_x, g.origin[0]) - o[0]) / d[0]
        };
        let mut t_max_y = if d[1].abs() < 1e-12 {
            f64::INFINITY
        } else {
            (next_bound(cy, step_y, g.origin[1]) - o[1]) / d[1]
        };
        let t_dx = if d[0].abs() < 1e-12 {
            f64::INFINITY
        } else {
            res / d[0].abs()
        };
        let t_dy = if d[1].abs() < 1e-12 {
            f64::INFINITY
        } else {
            res / d[1].abs()
        };
        loop {
            let t;
            if t_max_x < t_max_y {
                t = t_max_x;
                t_max_x += t_dx;
                cx += step_x;
            } else {
                t = t_max_y;
                t_max_y += t_dy;
                cy += step_y;
            }
            if t > self.lidar_range {
                return self.lidar_range;
            }
            if g.is_occupied(cx, cy) {
                return t;
            }
        }
    }

    /// Resets the arm to rest instantly, as the host does after every attempt (a held object
    /// follows).
    pub fn reset_arm(&mut self) {
        self.arm = self.robot.arm.rest;
        self.update_held();
    }

    fn update_held(&mut self) {
        let g = self.grasp_point();
        let (yaw, _) = self.gripper_yaw_pitch();
        let rot = self.held_frame();
        for o in &mut self.objects {
            if let Some((off, dyaw)) = o.held {
                let w = rot * off;
                o.center = [g[0] + w.x, g[1] + w.y, g[2] + w.z];
                o.yaw = wrap_angle(yaw + dyaw);
            }
        }
    }

    /// Applies one control tick's command.
    pub fn apply(&mut self, cmd: &SkillCommand) {
        self.tick += 1;
        // Base.
        let v = if cmd.base[0].is_finite() {
            cmd.base[0].clamp(
                -self.robot.max_linear_velocity,
                self.robot.max_linear_velocity,
            )
        } else {
            0.0
        };
        let w = if cmd.base[1].is_finite() {
            cmd.base[1].clamp(
                -self.robot.max_angular_velocity,
                self.robot.max_angular_velocity,
            )
        } else {
            0.0
        };
        let start = self.base;
        let h = DT / SUBSTEPS as f64;
        for _ in 0..SUBSTEPS {
            let next = geom::integrate_unicycle(self.base, [v, w], h);
            if !self.base_collides(next) {
                self.base = next;
            } else {
                self.base_collisions += 1;
                let turn = [self.base[0], self.base[1], next[2]];
                if !self.base_collides(turn) {
                    self.base = turn;
                }
            }
        }
        let moved = geom::dist2([start[0], start[1]], [self.base[0], self.base[1]]);
        let dir = if v < 0.0 { -1.0 } else { 1.0 };
        self.base_velocity = [dir * moved / DT, wrap_angle(self.base[2] - start[2]) / DT];
        // Arm.
        let arm: &ArmSpec = &self.robot.arm;
        match cmd.arm {
            ArmCommand::Hold => {}
            ArmCommand::Position(t) => {
                for ((q, t), l) in self.arm.iter_mut().zip(t).zip(&arm.limits) {
                    if t.is_finite() {
                        *q = move_toward(*q, t, l.max_velocity * DT);
                    }
                }
            }
            ArmCommand::Velocity(vel) => {
                for ((q, v), l) in self.arm.iter_mut().zip(vel).zip(&arm.limits) {
                    if v.is_finite() {
                        *q += v.clamp(-l.max_velocity, l.max_velocity) * DT;
                    }
                }
            }
        }
        let mut q = self.arm;
        self.robot.arm.clamp(&mut q);
        self.arm = q;
        self.update_held();
        // Gripper.
        let g = self.grasp_point();
        match cmd.gripper {
            GripperCommand::Keep => {}
            GripperCommand::Close => {
                self.gripper.closed = true;
                if self.gripper.holding.is_none() && self.gripper.handle.is_none() {
                    self.try_grasp(g);
                }
            }
            GripperCommand::Open => {
                self.gripper.closed = false;
                self.gripper.handle = None;
                if let Some(id) = self.gripper.holding.take() {
                    self.release(id);
                }
            }
        }
        // Handle follows the grasp point.
        if let Some(id) = self.gripper.handle
            && let Some(k) = self.joints.iter().position(|j| j.id == id)
        {
            {
                let j = &self.joints[k];
                // Like a stiff spring with damping (stiffness / damping = 10 / s): the joint
                // closes part of the gap to the grasp point's projection every tick.
                let want = j.project(g);
                let gain = 1.0 - (-10.0 * DT).exp();
                let next = move_toward(
                    j.position,
                    j.position + gain * (want - j.position),
                    j.max_rate * DT,
                );
                let blocked = j.panel_at(next).is_some_and(|(a, b)| {
                    seg_point_distance([self.base[0], self.base[1]], a, b) < self.robot.base_radius
                });
                if !blocked {
                    self.move_joint(k, next);
                }
                if dist3(self.joints[k].handle(), g) > self.robot.grasp_radius {
                    self.gripper.handle = None;
                    self.lost_holds += 1;
                }
            }
        }
        self.account_collisions();
        self.trace.push(g);
        self.base_trace.push(self.base);
    }

    fn try_grasp(&mut self, g: [f64; 3]) {
        let radius = self.robot.grasp_radius;
        let mut best: Option<(f64, usize)> = None;
        for (i, o) in self.objects.iter().enumerate() {
            let l = geom::to_box_frame([o.center[0], o.center[1]], o.yaw, [g[0], g[1]]);
            let dx = (l[0].abs() - o.half_extents[0]).max(0.0);
            let dy = (l[1].abs() - o.half_extents[1]).max(0.0);
            let dz = ((g[2] - o.center[2]).abs() - o.half_extents[2]).max(0.0);
            let d = (dx * dx + dy * dy + dz * dz).sqrt();
            if d <= radius && best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, i));
            }
        }
        if let Some((_, i)) = best {
            let (yaw, _) = self.gripper_yaw_pitch();
            let rot = self.held_frame();
            let o = &mut self.objects[i];
            let off = rot.inverse()
                * Vector3::new(o.center[0] - g[0], o.center[1] - g[1], o.center[2] - g[2]);
            o.held = Some((off, wrap_angle(o.yaw - yaw)));
            o.on = None;
            self.gripper.holding = Some(o.id);
            return;
        }
        let handle = self
            .joints
            .iter()
            .map(|j| (dist3(j.handle(), g), j.id))
            .filter(|(d, _)| *d <= radius)
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((_, id)) = handle {
            self.gripper.handle = Some(id);
        }
    }

    fn release(&mut self, id: u32) {
        let surfaces: Vec<(usize, [f64; 3])> = (0..self.surfaces.len())
            .map(|i| (i, self.surface_center(i)))
            .collect();
        let Some(o) = self.objects.iter_mut().find(|o| o.id == id) else {
            return;
        };
        o.held = None;
        let bottom = o.center[2] - o.half_extents[2];
        let below = surfaces
            .iter()
            .filter(|(i, c)| {
                let s = &self.surfaces[*i];
                let l = geom::to_box_frame([c[0], c[1]], s.yaw, [o.center[0], o.center[1]]);
                l[0].abs() <= s.half_size[0]
                    && l[1].abs() <= s.half_size[1]
                    && c[2] <= bottom + 0.02
            })
            .max_by(|a, b| a.1[2].total_cmp(&b.1[2]));
        let (on, z) = match below {
            Some(&(i, c)) => (Some(i), c[2]),
            None => (None, 0.0),
        };
        o.last_drop = Some(bottom - z);
        o.center[2] = z + o.half_extents[2];
        o.on = on;
        o.rest_bottom = z;
    }

    fn account_collisions(&mut self) {
        let arm = &self.robot.arm;
        let pts = arm.points(&self.arm);
        let chain = [pts.shoulder, pts.elbow, pts.wrist, pts.grasp];
        let mut samples = Vec::new();
        for w in chain.windows(2) {
            for k in 0..=6 {
                let t = k as f64 / 6.0;
                let p = [
                    w[0][0] + t * (w[1][0] - w[0][0]),
                    w[0][1] + t * (w[1][1] - w[0][1]),
                    w[0][2] + t * (w[1][2] - w[0][2]),
                ];
                samples.push(base_to_world(self.base, p));
            }
        }
        for o in &self.objects {
            if o.held.is_some() {
                samples.push(o.center);
            }
        }
        if let Some(p) = samples
            .iter()
            .find(|p| self.solids.iter().any(|s| s.contains(**p, 0.005)))
        {
            self.arm_collisions += 1;
            if self.first_arm_collision.is_none() {
                self.first_arm_collision = Some(*p);
            }
        }
    }

    /// The host's Go-to check: footprint distance ≤ 1 m and bearing within ±0.6 rad; for rooms,
    /// the base centre inside the rectangle.
    pub fn goto_success(&self, id: u32) -> bool {
        let Some(t) = self.target_info(id) else {
            return false;
        };
        let p = [self.base[0], self.base[1]];
        if t.kind == TargetKind::Room {
            return crate::approach::inside_rect(&t, p, 0.0);
        }
        crate::approach::footprint_distance(&t, p) <= 1.0
            && geom::bearing(self.base, [t.position[0], t.position[1]]).abs() <= 0.6
    }

    /// The host's Pick check: held and its bottom at least 0.05 m above where it rested.
    pub fn pick_success(&self, id: u32) -> bool {
        self.object(id).is_some_and(|o| {
            self.gripper.holding == Some(id)
                && o.center[2] - o.half_extents[2] >= o.rest_bottom + 0.05
        })
    }

    /// The host's Put check: released and resting on a surface of `place`.
    pub fn put_success(&self, id: u32, place: u32) -> bool {
        self.object(id).is_some_and(|o| {
            o.held.is_none()
                && o.on.is_some_and(|s| {
                    let surf = &self.surfaces[s];
                    let c = self.surface_center(s);
                    let l = geom::to_box_frame([c[0], c[1]], surf.yaw, [o.center[0], o.center[1]]);
                    surf.owner == place
                        && l[0].abs() <= surf.half_size[0]
                        && l[1].abs() <= surf.half_size[1]
                        && (o.center[2] - o.half_extents[2] - c[2]).abs() <= 0.03
                })
        })
    }
}

fn ray_segment(o: [f64; 2], d: [f64; 2], a: [f64; 2], b: [f64; 2]) -> Option<f64> {
    let e = [b[0] - a[0], b[1] - a[1]];
    let den = d[0] * e[1] - d[1] * e[0];
    if den.abs() < 1e-12 {
        return None;
    }
    let w = [a[0] - o[0], a[1] - o[1]];
    let t = (w[0] * e[1] - w[1] * e[0]) / den;
    let u = (w[0] * d[1] - w[1] * d[0]) / den;
    (t >= 0.0 && (0.0..=1.0).contains(&u)).then_some(t)
}

/// Runs a skill on the simulator until it reports Done or Failed or the request's budget runs
/// out; returns the final status (Running when the budget ran out) and the ticks used.
pub fn run(skill: &mut dyn Skill, request: &SkillRequest, sim: &mut Sim) -> (SkillStatus, u32) {
    if let Err(e) = skill.begin(request) {
        return (SkillStatus::Failed(format!("begin: {e}")), 0);
    }
    sim.tick = 0;
    let target = request.target.id;
    let place = request.place.as_ref().map(|p| p.id);
    for t in 0..request.budget_ticks {
        let obs = sim.observe(target, place);
        let cmd = match skill.step(&obs) {
            Ok(c) => c,
            Err(e) => {
                skill.end();
                return (SkillStatus::Failed(format!("step: {e}")), t);
            }
        };
        sim.apply(&cmd);
        if cmd.status != SkillStatus::Running {
            skill.end();
            return (cmd.status, t + 1);
        }
    }
    skill.end();
    (SkillStatus::Running, request.budget_ticks)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lidar_sees_walls_at_the_right_distance() {
        let sim = Sim::new(RobotSpec::default(), [4.0, 3.0], 0.05, [1.0, 1.5, 0.0]);
        let l = sim.lidar();
        // Beam 90 points along +x: the wall cell starts at x = 3.95.
        assert!((l.ranges[90] - 2.95).abs() < 1e-6, "{}", l.ranges[90]);
        // Beam 0 points along -x: the wall cell ends at x = 0.05.
        assert!((l.ranges[0] - 0.95).abs() < 1e-6, "{}", l.ranges[0]);
        // Beam 135 points along +y: the wall starts at y = 2.95.
        assert!((l.ranges[135] - 1.45).abs() < 1e-6, "{}", l.ranges[135]);
    }

    #[test]
    fn base_stops_at_walls() {
        let mut sim = Sim::new(RobotSpec::default(), [4.0, 3.0], 0.05, [3.0, 1.5, 0.0]);
        let cmd = SkillCommand {
            base: [1.0, 0.0],
            ..SkillCommand::idle()
        };
        for _ in 0..60 {
            sim.apply(&cmd);
        }
        assert!(
            sim.base[0] <= 3.95 - 0.3 + 1e-9 && sim.base[0] > 3.5,
            "{:?}",
            sim.base
        );
        assert!(sim.base_collisions > 0);
    }

    #[test]
    fn magic_grasp_holds_and_release_drops_onto_the_surface() {
        let mut sim = Sim::new(RobotSpec::default(), [4.0, 3.0], 0.05, [1.0, 1.5, 0.0]);
        sim.add_furniture(10, "table", [2.0, 1.5, 0.375], 0.0, [0.4, 0.6, 0.375], true);
        let top = sim.surfaces.len() - 1;
        let g = sim.grasp_point();
        // An object right at the grasp point's height, 0.1 m from it: within the radius.
        sim.objects.push(SimObject {
            id: 1,
            name: "can".into(),
            center: [g[0] + 0.13, g[1], g[2]],
            half_extents: [0.03, 0.03, 0.06],
            yaw: 0.0,
            on: None,
            rest_bottom: 0.0,
            last_drop: None,
            held: None,
        });
        sim.apply(&SkillCommand {
            gripper: GripperCommand::Close,
            ..SkillCommand::idle()
        });
        assert_eq!(sim.gripper.holding, Some(1));
        for _ in 0..60 {
            sim.apply(&SkillCommand {
                arm: ArmCommand::Position([0.4, 0.0, 0.0, 0.0, 0.0]),
                ..SkillCommand::idle()
            });
        }
        let g2 = sim.grasp_point();
        assert!(geom::dist3(g2, g) > 0.3, "the arm moved");
        let o = sim.object(1).expect("object").clone();
        assert!(
            (geom::dist3(o.center, g2) - 0.13).abs() < 1e-9,
            "held rigidly"
        );
        // The offset keeps its direction while the gripper pitches (yaw unchanged).
        assert!(
            geom::dist3(o.center, [g2[0] + 0.13, g2[1], g2[2]]) < 1e-9,
            "{:?}",
            o.center
        );
        // With pitching holds it turns up with the gripper's pitch, from rest to horizontal.
        let mut pitched = sim.clone();
        pitched.held_pitches = true;
        pitched.arm = pitched.robot.arm.rest;
        pitched.objects[0].held = None;
        pitched.gripper.holding = None;
        pitched.objects[0].center = [g[0] + 0.13, g[1], g[2]];
        pitched.apply(&SkillCommand {
            gripper: GripperCommand::Close,
            ..SkillCommand::idle()
        });
        for _ in 0..60 {
            pitched.apply(&SkillCommand {
                arm: ArmCommand::Position([0.4, 0.0, 0.0, 0.0, 0.0]),
                ..SkillCommand::idle()
            });
        }
        let rest = RobotSpec::default().arm.rest;
        let up = -(rest[2] + rest[3] + rest[4]);
        let p = pitched.object(1).expect("object").center;
        assert!((p[2] - (1.12 + 0.13 * up.sin())).abs() < 1e-9, "{p:?}");
        // Release over the table: it drops onto the top.
        sim.base = [1.0, 1.5, 0.0];
        sim.objects[0].held = None;
        sim.objects[0].center = [2.0, 1.5, 1.0];
        sim.gripper.holding = Some(1);
        sim.apply(&SkillCommand {
            gripper: GripperCommand::Open,
            ..SkillCommand::idle()
        });
        let o = sim.object(1).expect("object");
        assert_eq!(o.on, Some(top));
        assert!((o.center[2] - 0.81).abs() < 1e-9);
        assert!((o.last_drop.unwrap_or(0.0) - 0.19).abs() < 1e-9);
        assert!(sim.put_success(1, 10));
    }

    #[test]
    fn handle_drags_the_door_along_its_arc() {
        let mut sim = Sim::new(
            RobotSpec::default(),
            [5.0, 5.0],
            0.05,
            [2.0, 1.0, std::f64::consts::FRAC_PI_2],
        );
        sim.add_fridge(20, "fridge", [2.5, 3.5], &[0.85], 0.35, 1.0);
        let j = sim.joint(20).expect("door").clone();
        let h = j.handle();
        // Pretend the grasp point is at the handle by grasping it directly.
        sim.gripper.handle = Some(20);
        sim.gripper.closed = true;
        let rotated = geom::rotate_about(h, j.anchor, j.axis, 0.3);
        let pos = sim.joints[0].project(rotated);
        assert!((pos - 0.3).abs() < 1e-9);
        let closing = geom::rotate_about(h, j.anchor, j.axis, -0.2);
        assert_eq!(
            sim.joints[0].project(closing),
            0.0,
            "clamped at the lower limit"
        );
    }
}
