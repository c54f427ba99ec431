//! Scene files: the TOML format ([`format`](mod@format)), its validation, and the validated model ([`model`]).
//!
//! Every error names the file, line and field ([`SourceError`]).

pub mod bounds;
pub mod format;
mod layout;
pub mod model;

pub use model::{
    Affordances, Frame, Furniture, JointDef, LocalBox, ObjectShape, Room, Scene, SceneObject,
    SurfaceDef, WorldBox,
};

use crate::source::{Source, SourceError};
use format::{BoxEntry, FurnitureEntry, JointEntry, ObjectEntry, SceneFile};
use homie_plugin_api::JointKind;
use homie_plugin_api::text::names;
use std::collections::BTreeMap;
use std::path::Path;
use toml::Spanned;

/// Reads and validates a scene file.
pub fn load(path: &Path) -> Result<Scene, SourceError> {
    parse(&Source::read(path)?)
}

/// Validates a scene from its source text.
pub fn parse(source: &Source) -> Result<Scene, SourceError> {
    let file: SceneFile = source.parse()?;
    Validator {
        source,
        size: [0.0; 2],
        names: BTreeMap::new(),
    }
    .scene(file)
}

struct Validator<'a> {
    source: &'a Source,
    /// The floor's extent (once checked).
    size: [f64; 2],
    /// Lower-cased names already used, for uniqueness.
    names: BTreeMap<String, String>,
}

impl Validator<'_> {
    fn fail<T>(&self, value: &Spanned<T>, field: &str, message: impl Into<String>) -> SourceError {
        self.source.error(value, field, message)
    }

    fn unique_name(&mut self, name: &Spanned<String>, field: &str) -> Result<String, SourceError> {
        let text = name.get_ref().trim().to_string();
        if let Some(problem) = names::problem(&text) {
            return Err(self.fail(name, field, format!("a name {problem}")));
        }
        if let Some(kind) = self.names.get(&text.to_lowercase()) {
            return Err(self.fail(
                name,
                field,
                format!("name `{text}` is already used by a {kind}"),
            ));
        }
        self.names.insert(text.to_lowercase(), field.to_string());
        Ok(text)
    }

    fn scene(mut self, file: SceneFile) -> Result<Scene, SourceError> {
        let size = *file.scene.size.get_ref();
        if !size.iter().all(|v| *v > 0.0 && *v <= bounds::MAX_SIDE) {
            return Err(self.fail(
                &file.scene.size,
                "scene.size",
                format!("must be two sizes in (0, {}] m", bounds::MAX_SIDE),
            ));
        }
        if !(file.scene.wall_height > 0.0 && file.scene.wall_height <= bounds::MAX_WALL_HEIGHT) {
            return Err(self.fail(
                &file.scene.size,
                "scene.wall_height",
                format!("must be in (0, {}] m", bounds::MAX_WALL_HEIGHT),
            ));
        }
        self.size = size;
        if let Some(list) = bounds::too_many(&file) {
            return Err(self.source.error_at(
                list.span,
                list.field,
                format!("{} entries, more than the {} allowed", list.count, list.max),
            ));
        }
        let start = *file.robot.start.get_ref();
        if !start.iter().all(|v| v.is_finite())
            || !(0.0..=size[0]).contains(&start[0])
            || !(0.0..=size[1]).contains(&start[1])
        {
            return Err(self.fail(
                &file.robot.start,
                "robot.start",
                "must be a pose [x, y, yaw] inside the scene",
            ));
        }
        let mut rooms = Vec::new();
        for entry in &file.rooms {
            let name = self.unique_name(&entry.name, "room.name")?;
            self.aliases(&entry.aliases, &entry.name, "room.aliases")?;
            let max = *entry.max.get_ref();
            if !(self.inside(entry.min, 0.0) && self.inside(max, 0.0)) {
                return Err(self.fail(&entry.max, "room.max", "must lie inside the scene"));
            }
            if !(entry.min[0] < max[0] && entry.min[1] < max[1]) {
                return Err(self.fail(
                    &entry.max,
                    "room.max",
                    format!("room `{name}`: max must exceed min"),
                ));
            }
            rooms.push(Room {
                name,
                aliases: entry.aliases.clone(),
                min: entry.min,
                max,
            });
        }
        let mut walls = Vec::new();
        for entry in &file.walls {
            let from = *entry.from.get_ref();
            let (dx, dy) = (entry.to[0] - from[0], entry.to[1] - from[1]);
            let length = dx.hypot(dy);
            if !(entry.thickness > 0.0 && entry.thickness <= bounds::MAX_WALL_THICKNESS) {
                return Err(self.fail(
                    &entry.from,
                    "wall.thickness",
                    format!("must be in (0, {}] m", bounds::MAX_WALL_THICKNESS),
                ));
            }
            if !(self.inside(from, entry.thickness) && self.inside(entry.to, entry.thickness)) {
                return Err(self.fail(&entry.from, "wall.from", "must lie inside the scene"));
            }
            if length <= 1e-6 {
                return Err(self.fail(&entry.from, "wall.from", "a wall must have a length"));
            }
            let height = file.scene.wall_height;
            walls.push(WorldBox {
                center: [from[0] + dx / 2.0, from[1] + dy / 2.0, height / 2.0],
                yaw: dy.atan2(dx),
                half: [
                    length / 2.0 + entry.thickness / 2.0,
                    entry.thickness / 2.0,
                    height / 2.0,
                ],
            });
        }
        let mut furniture = Vec::new();
        for entry in &file.furniture {
            furniture.push(self.furniture(entry)?);
        }
        let mut objects = Vec::new();
        for entry in &file.objects {
            objects.push(self.object(entry, &furniture)?);
        }
        let scene = Scene {
            name: file.scene.name.clone(),
            file: self.source.file.clone(),
            size,
            wall_height: file.scene.wall_height,
            robot_start: start,
            rooms,
            walls,
            furniture,
            objects,
        };
        match layout::problem(&scene) {
            None => Ok(scene),
            Some(problem) => Err(self.layout_error(&file, &scene, problem)),
        }
    }

    /// The error of a layout problem, at the piece it is about.
    fn layout_error(
        &self,
        file: &SceneFile,
        scene: &Scene,
        problem: layout::Problem,
    ) -> SourceError {
        let furniture = |i: usize| &scene.furniture[i].name;
        match problem {
            layout::Problem::FurnitureInWall(i) => self.fail(
                &file.furniture[i].name,
                "furniture.position",
                format!("`{}` sinks into a wall", furniture(i)),
            ),
            layout::Problem::FurnitureInFurniture(i, other) => self.fail(
                &file.furniture[i].name,
                "furniture.position",
                format!("`{}` sinks into `{}`", furniture(i), furniture(other)),
            ),
            layout::Problem::StartBlocked(what) => self.fail(
                &file.robot.start,
                "robot.start",
                match what {
                    Some(i) => format!("the robot's base at its start overlaps `{}`", furniture(i)),
                    None => "the robot's base at its start overlaps a wall".to_string(),
                },
            ),
            layout::Problem::ObjectInObject(i, other) => self.fail(
                &file.objects[i].name,
                "object.at",
                format!(
                    "`{}` sinks into `{}` on the same surface",
                    scene.objects[i].name, scene.objects[other].name
                ),
            ),
        }
    }

    /// Whether `p` lies on the floor, or at most `margin` beyond its edges.
    fn inside(&self, p: [f64; 2], margin: f64) -> bool {
        (0..2).all(|k| p[k] >= -margin - 1e-9 && p[k] <= self.size[k] + margin + 1e-9)
    }

    /// Checks the aliases of the entry named at `at`: each a valid name.
    fn aliases<T>(
        &self,
        aliases: &[String],
        at: &Spanned<T>,
        field: &str,
    ) -> Result<(), SourceError> {
        match aliases
            .iter()
            .find_map(|alias| names::problem(alias.trim()))
        {
            Some(problem) => Err(self.fail(at, field, format!("an alias {problem}"))),
            None => Ok(()),
        }
    }

    /// Checks a category (planners read it as a name).
    fn category<T>(&self, category: &str, at: &Spanned<T>, field: &str) -> Result<(), SourceError> {
        match names::problem(category.trim()) {
            Some(problem) => Err(self.fail(at, field, format!("a category {problem}"))),
            None => Ok(()),
        }
    }

    fn boxes(
        &self,
        entries: &[BoxEntry],
        at: &Spanned<impl Sized>,
        field: &str,
    ) -> Result<Vec<LocalBox>, SourceError> {
        entries
            .iter()
            .map(|b| {
                if b.size.iter().all(|v| *v > 0.0 && v.is_finite())
                    && b.at.iter().all(|v| v.is_finite())
                {
                    Ok(LocalBox {
                        center: b.at,
                        half: b.size.map(|v| v / 2.0),
                    })
                } else {
                    Err(self.fail(
                        at,
                        field,
                        "every part needs a positive, finite size and a finite centre",
                    ))
                }
            })
            .collect()
    }

    fn affordances(
        &self,
        list: &Spanned<Vec<String>>,
        field: &str,
    ) -> Result<Affordances, SourceError> {
        let mut affordances = Affordances::default();
        for name in list.get_ref() {
            if !affordances.set(name) {
                return Err(self.fail(
                    list,
                    field,
                    format!(
                        "unknown affordance `{name}` (expected one of {})",
                        Affordances::NAMES.join(", ")
                    ),
                ));
            }
        }
        Ok(affordances)
    }

    fn furniture(&mut self, entry: &FurnitureEntry) -> Result<Furniture, SourceError> {
        let name = self.unique_name(&entry.name, "furniture.name")?;
        self.aliases(&entry.aliases, &entry.name, "furniture.aliases")?;
        self.category(&entry.category, &entry.name, "furniture.category")?;
        if !self.inside(entry.position, 0.0) {
            return Err(self.fail(
                &entry.name,
                "furniture.position",
                format!("`{name}` must stand inside the scene"),
            ));
        }
        let affordances = self.affordances(&entry.affordances, "furniture.affordances")?;
        if affordances.graspable {
            return Err(self.fail(
                &entry.affordances,
                "furniture.affordances",
                format!("furniture `{name}` cannot be graspable; make it an [[object]]"),
            ));
        }
        let parts = self.boxes(&entry.parts, &entry.name, "furniture.parts")?;
        let joint = entry
            .joint
            .as_ref()
            .map(|j| self.joint(j, &name))
            .transpose()?;
        if affordances.openable != joint.is_some() {
            return Err(self.fail(
                &entry.affordances,
                "furniture.affordances",
                format!("furniture `{name}`: `openable` requires a [furniture.joint] and a joint requires `openable`"),
            ));
        }
        if parts.is_empty() && joint.is_none() {
            return Err(self.fail(
                &entry.name,
                "furniture.parts",
                format!("furniture `{name}` has no parts"),
            ));
        }
        let mut surfaces: Vec<SurfaceDef> = Vec::new();
        for (k, s) in entry.surfaces.iter().enumerate() {
            let size = *s.size.get_ref();
            let surface_name = s.name.clone().unwrap_or_else(|| format!("surface{k}"));
            if !(size[0] > 0.0 && size[1] > 0.0 && s.clearance > 0.0) {
                return Err(self.fail(
                    &s.size,
                    "furniture.surface.size",
                    format!(
                        "surface `{surface_name}` of `{name}` needs a positive size and clearance"
                    ),
                ));
            }
            if surfaces.iter().any(|o| o.name == surface_name) {
                return Err(self.fail(
                    &s.size,
                    "furniture.surface.name",
                    format!("`{name}` has two surfaces named `{surface_name}`"),
                ));
            }
            if s.on_link && joint.is_none() {
                return Err(self.fail(
                    &s.size,
                    "furniture.surface.on_link",
                    format!(
                        "surface `{surface_name}` of `{name}` is on_link but `{name}` has no joint"
                    ),
                ));
            }
            surfaces.push(SurfaceDef {
                name: surface_name,
                center: s.at,
                half: size.map(|v| v / 2.0),
                clearance: s.clearance,
                inside: s.inside,
                on_link: s.on_link,
            });
        }
        if affordances.receptacle && !surfaces.iter().any(|s| !s.inside) {
            return Err(self.fail(
                &entry.affordances,
                "furniture.affordances",
                format!("`{name}` is a receptacle but has no surface with inside = false"),
            ));
        }
        if affordances.container && !surfaces.iter().any(|s| s.inside) {
            return Err(self.fail(
                &entry.affordances,
                "furniture.affordances",
                format!("`{name}` is a container but has no surface with inside = true"),
            ));
        }
        if !(surfaces.is_empty() || affordances.receptacle || affordances.container) {
            return Err(self.fail(
                &entry.affordances,
                "furniture.affordances",
                format!("`{name}` has surfaces but is neither a receptacle nor a container"),
            ));
        }
        Ok(Furniture {
            name,
            aliases: entry.aliases.clone(),
            category: entry.category.clone(),
            frame: Frame {
                x: entry.position[0],
                y: entry.position[1],
                yaw: entry.yaw,
            },
            affordances,
            parts,
            surfaces,
            joint,
            color: parse_color(entry.color.as_deref()).unwrap_or([150, 120, 90]),
        })
    }

    fn joint(&self, entry: &JointEntry, owner: &str) -> Result<JointDef, SourceError> {
        let kind = match entry.kind.get_ref().as_str() {
            "revolute" => JointKind::Revolute,
            "prismatic" => JointKind::Prismatic,
            other => {
                return Err(self.fail(
                    &entry.kind,
                    "furniture.joint.kind",
                    format!("`{other}` is not a joint kind (expected revolute or prismatic)"),
                ));
            }
        };
        let axis = *entry.axis.get_ref();
        let norm = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
        if !(norm > 1e-9 && norm.is_finite()) {
            return Err(self.fail(
                &entry.axis,
                "furniture.joint.axis",
                format!("joint of `{owner}` needs a non-zero axis"),
            ));
        }
        let range = *entry.range.get_ref();
        if !range.iter().all(|v| v.is_finite()) || range[0] >= range[1] {
            return Err(self.fail(
                &entry.range,
                "furniture.joint.range",
                format!("joint of `{owner}`: range must be [closed, open] with closed < open"),
            ));
        }
        let open_at = *entry.open_at.get_ref();
        if !(range[0] <= entry.closed_at && entry.closed_at < open_at && open_at <= range[1]) {
            return Err(self.fail(
                &entry.open_at,
                "furniture.joint.open_at",
                format!("joint of `{owner}`: need range[0] <= closed_at < open_at <= range[1]"),
            ));
        }
        let parts = self.boxes(entry.parts.get_ref(), &entry.parts, "furniture.joint.parts")?;
        if parts.is_empty() {
            return Err(self.fail(
                &entry.parts,
                "furniture.joint.parts",
                format!("joint of `{owner}` needs at least one part"),
            ));
        }
        if !(entry.mass > 0.0 && entry.mass <= bounds::MAX_LINK_MASS) {
            return Err(self.fail(
                &entry.parts,
                "furniture.joint.mass",
                format!(
                    "joint of `{owner}`: must be in (0, {}] kg",
                    bounds::MAX_LINK_MASS
                ),
            ));
        }
        Ok(JointDef {
            kind,
            anchor: entry.anchor,
            axis: axis.map(|v| v / norm),
            range,
            open_at,
            closed_at: entry.closed_at,
            handle: entry.handle,
            parts,
            mass: entry.mass,
        })
    }

    fn object(
        &mut self,
        entry: &ObjectEntry,
        furniture: &[Furniture],
    ) -> Result<SceneObject, SourceError> {
        let name = self.unique_name(&entry.name, "object.name")?;
        self.aliases(&entry.aliases, &entry.name, "object.aliases")?;
        self.category(&entry.category, &entry.name, "object.category")?;
        let size = *entry.size.get_ref();
        if !size.iter().all(|v| *v > 0.0 && v.is_finite()) {
            return Err(self.fail(
                &entry.size,
                "object.size",
                format!("object `{name}` needs a positive size"),
            ));
        }
        let shape = match entry.shape.get_ref().as_str() {
            "box" => ObjectShape::Box(size.map(|v| v / 2.0)),
            "sphere" => ObjectShape::Sphere(size[0] / 2.0),
            "cylinder" => ObjectShape::Cylinder {
                half_height: size[2] / 2.0,
                radius: size[0] / 2.0,
            },
            other => {
                return Err(self.fail(
                    &entry.shape,
                    "object.shape",
                    format!("`{other}` is not a shape (expected box, sphere or cylinder)"),
                ));
            }
        };
        if !(entry.mass > 0.0 && entry.mass <= bounds::MAX_OBJECT_MASS) {
            return Err(self.fail(
                &entry.name,
                "object.mass",
                format!(
                    "object `{name}`: must be in (0, {}] kg",
                    bounds::MAX_OBJECT_MASS
                ),
            ));
        }
        let affordances = self.affordances(&entry.affordances, "object.affordances")?;
        let on = entry.on.get_ref();
        let (furniture_index, host) = furniture
            .iter()
            .enumerate()
            .find(|(_, f)| f.name.eq_ignore_ascii_case(on))
            .ok_or_else(|| {
                self.fail(
                    &entry.on,
                    "object.on",
                    format!("object `{name}`: no furniture named `{on}`"),
                )
            })?;
        let surface_index = match &entry.surface {
            Some(wanted) => host
                .surfaces
                .iter()
                .position(|s| s.name == *wanted.get_ref())
                .ok_or_else(|| {
                    self.fail(
                        wanted,
                        "object.surface",
                        format!("`{on}` has no surface named `{}`", wanted.get_ref()),
                    )
                })?,
            None if host.surfaces.is_empty() => {
                return Err(self.fail(
                    &entry.on,
                    "object.on",
                    format!("`{on}` has no surface to put `{name}` on"),
                ));
            }
            None => 0,
        };
        let surface = &host.surfaces[surface_index];
        let half = shape.half_extents();
        let fits = entry.at[0].abs() + half[0].min(half[1]) <= surface.half[0] + 1e-9
            && entry.at[1].abs() + half[0].min(half[1]) <= surface.half[1] + 1e-9
            && 2.0 * half[2] <= surface.clearance;
        if !fits {
            return Err(self.fail(
                &entry.on,
                "object.at",
                format!(
                    "object `{name}` does not fit on surface `{}` of `{on}` at {:?}",
                    surface.name, entry.at
                ),
            ));
        }
        Ok(SceneObject {
            name,
            aliases: entry.aliases.clone(),
            category: entry.category.clone(),
            shape,
            furniture: furniture_index,
            surface: surface_index,
            offset: entry.at,
            yaw: entry.yaw,
            mass: entry.mass,
            affordances,
            color: parse_color(entry.color.as_deref()).unwrap_or([200, 200, 200]),
        })
    }
}

/// Parses `#rrggbb`.
fn parse_color(text: Option<&str>) -> Option<[u8; 3]> {
    let hex = text?.strip_prefix('#')?;
    if hex.len() != 6 {
        return None;
    }
    let channel = |i: usize| u8::from_str_radix(hex.get(i..i + 2)?, 16).ok();
    Some([channel(0)?, channel(2)?, channel(4)?])
}

#[cfg(test)]
mod tests;
