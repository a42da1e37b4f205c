//! Objects as data: a rigid body of convex parts, its mass and friction, where it stands on the table and
//! where the pre-grasp puts the four fingertips (given in the file, or found on the geometry by the
//! programmed pre-grasp shape). The true surface normal at each grasp point is computed from the geometry
//! (ground truth for evaluating exploration). Format: `docs/objects.md`.

use crate::error::{check_finite, Error, Result};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::Deserialize;
use std::path::Path;

/// The object file format version this reader understands.
pub const OBJECT_VERSION: u32 = 1;

/// Finger order of the grasp points (the Allegro layout).
pub const FINGERS: [&str; 4] = ["index", "middle", "ring", "thumb"];

/// Most points of one `hull` part of an object file: above it the file is refused (a hull of 1,000 points
/// makes every contact query slow).
pub const MAX_HULL_POINTS: usize = 256;

/// Up to this many hull points the face planes are enumerated exactly (every triple); above, they come from
/// parry3d's convex hull.
const EXACT_HULL_POINTS: usize = 32;

/// Largest distance (m) a grasp point may lie from the object surface.
pub const SURFACE_TOLERANCE: f64 = 0.002;

/// Azimuths (rad, about the vertical axis through the object's centre, from object x) of the programmed
/// pre-grasp shape's fingers, index, middle, ring, thumb: the three fingers spread over 60 degrees on the +x
/// side, the thumb opposite.
pub const FINGER_AZIMUTHS: [f64; 4] = [
    std::f64::consts::FRAC_PI_6,
    0.0,
    -std::f64::consts::FRAC_PI_6,
    std::f64::consts::PI,
];

/// Lowest height (m) above the table of a found grasp point: below it the finger links would reach the table.
pub const MIN_CONTACT_HEIGHT: f64 = 0.02;

/// Horizontal extent (m) of the objects whose grasp points the pre-grasp shape can find and the hand can reach:
/// the distance between the thumb's and the middle finger's contacts, along object x.
pub const GRASP_WIDTH_RANGE: (f64, f64) = (0.03, 0.11);

const BUILTIN: [(&str, &str); 3] = [
    ("obj1", include_str!("../../data/objects/obj1.json")),
    ("obj2", include_str!("../../data/objects/obj2.json")),
    ("obj3", include_str!("../../data/objects/obj3.json")),
];

/// Names of the objects embedded in the binary (`--object NAME`).
pub fn builtin_names() -> Vec<&'static str> {
    BUILTIN.iter().map(|(n, _)| *n).collect()
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectFile {
    version: u32,
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default)]
    material: String,
    mass: f64,
    mu: f64,
    parts: Vec<PartFile>,
    placement: PlacementFile,
    #[serde(default)]
    grasp_points: Option<GraspFile>,
}

#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
enum PartFile {
    Box {
        half_extents: [f64; 3],
        #[serde(default)]
        position: [f64; 3],
        #[serde(default)]
        rpy: [f64; 3],
    },
    Cylinder {
        radius: f64,
        half_height: f64,
        #[serde(default)]
        position: [f64; 3],
        #[serde(default)]
        rpy: [f64; 3],
    },
    Hull {
        points: Vec<[f64; 3]>,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PlacementFile {
    x: f64,
    y: f64,
    #[serde(default)]
    yaw: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GraspFile {
    index: [f64; 3],
    middle: [f64; 3],
    ring: [f64; 3],
    thumb: [f64; 3],
}

/// One convex part of an object, in the object frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Part {
    /// A box with half extents, posed in the object frame.
    Box {
        /// Half extents along the part's x, y, z (m).
        half_extents: Vector3<f64>,
        /// Pose of the part in the object frame.
        pose: Isometry3<f64>,
    },
    /// A cylinder whose axis is the part's z axis.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Half height (m).
        half_height: f64,
        /// Pose of the part in the object frame.
        pose: Isometry3<f64>,
    },
    /// The convex hull of points (object frame), with its face planes.
    Hull {
        /// The points (m).
        points: Vec<Point3<f64>>,
        /// Outward face planes `(n, d)` with `n . x <= d` inside.
        planes: Vec<(Vector3<f64>, f64)>,
    },
}

impl Part {
    /// Signed distance (m, negative inside; exact on faces, a lower bound near edges outside) and the outward
    /// normal of the nearest face, for a point in the object frame.
    pub fn signed_distance(&self, p: &Point3<f64>) -> (f64, Vector3<f64>) {
        match self {
            Part::Box { half_extents, pose } => {
                let q = pose.inverse_transform_point(p);
                let mut best = (f64::NEG_INFINITY, Vector3::zeros());
                for i in 0..3 {
                    let d = q[i].abs() - half_extents[i];
                    if d > best.0 {
                        let mut n = Vector3::zeros();
                        n[i] = q[i].signum();
                        best = (d, n);
                    }
                }
                let outside = Vector3::from_fn(|i, _| (q[i].abs() - half_extents[i]).max(0.0));
                let d = if outside.norm() > 0.0 {
                    outside.norm()
                } else {
                    best.0
                };
                (d, pose.rotation * best.1)
            }
            Part::Cylinder {
                radius,
                half_height,
                pose,
            } => {
                let q = pose.inverse_transform_point(p);
                let r = (q.x * q.x + q.y * q.y).sqrt();
                let side = r - radius;
                let cap = q.z.abs() - half_height;
                let n = if side > cap {
                    if r > 0.0 {
                        Vector3::new(q.x / r, q.y / r, 0.0)
                    } else {
                        Vector3::x()
                    }
                } else {
                    Vector3::new(0.0, 0.0, q.z.signum())
                };
                let d = if side > 0.0 && cap > 0.0 {
                    (side * side + cap * cap).sqrt()
                } else {
                    side.max(cap)
                };
                (d, pose.rotation * n)
            }
            Part::Hull { planes, .. } => {
                let mut best = (f64::NEG_INFINITY, Vector3::zeros());
                for (n, d) in planes {
                    let s = n.dot(&p.coords) - d;
                    if s > best.0 {
                        best = (s, *n);
                    }
                }
                best
            }
        }
    }

    /// The lowest z of the part in a frame where the object frame has pose `pose`.
    fn min_z(&self, pose: &Isometry3<f64>) -> f64 {
        match self {
            Part::Box {
                half_extents,
                pose: pp,
            } => {
                let mut m = f64::INFINITY;
                for sx in [-1.0, 1.0] {
                    for sy in [-1.0, 1.0] {
                        for sz in [-1.0, 1.0] {
                            let c = Point3::new(
                                sx * half_extents.x,
                                sy * half_extents.y,
                                sz * half_extents.z,
                            );
                            m = m.min((pose * pp * c).z);
                        }
                    }
                }
                m
            }
            Part::Cylinder {
                radius,
                half_height,
                pose: pp,
            } => {
                let iso = pose * pp;
                let axis = iso.rotation * Vector3::z();
                let c = iso.translation.vector;
                // lowest point of a disc of radius r with normal axis: centre.z - r sqrt(1 - axis.z^2)
                let rim = radius * (1.0 - axis.z * axis.z).max(0.0).sqrt();
                (c.z + half_height * axis.z).min(c.z - half_height * axis.z) - rim
            }
            Part::Hull { points, .. } => points
                .iter()
                .map(|q| (pose * q).z)
                .fold(f64::INFINITY, f64::min),
        }
    }
}

/// Where the object stands on the table: its frame's x, y (m) and yaw (rad); the height is chosen so that
/// its lowest point touches the table top (z = 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// x on the table (m).
    pub x: f64,
    /// y on the table (m).
    pub y: f64,
    /// Rotation about the vertical (rad).
    pub yaw: f64,
}

/// Where an object's grasp points come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GraspSource {
    /// The file's `grasp_points`.
    File,
    /// Found on the geometry by the programmed pre-grasp shape ([`find_grasp_points`]).
    Found,
}

impl GraspSource {
    /// `file` or `found`.
    pub fn as_str(self) -> &'static str {
        match self {
            GraspSource::File => "file",
            GraspSource::Found => "found",
        }
    }
}

/// A validated object.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectSpec {
    /// Its name.
    pub name: String,
    /// What it looks like.
    pub description: String,
    /// Surface material (e.g. "tape", "paper").
    pub material: String,
    /// Mass (kg).
    pub mass: f64,
    /// Friction coefficient of its surface against the fingertips (and the table).
    pub mu: f64,
    /// Convex parts, object frame.
    pub parts: Vec<Part>,
    /// Where it stands on the table.
    pub placement: Placement,
    /// Grasp points of index, middle, ring, thumb (object frame, m).
    pub grasp_points: [Point3<f64>; 4],
    /// Whether the grasp points came from the file or were found on the geometry.
    pub grasp_source: GraspSource,
    /// True outward surface normals at the grasp points (object frame, unit), computed from the geometry.
    pub normals: [Vector3<f64>; 4],
    /// The file (or built-in name) it came from.
    pub source: String,
}

impl ObjectSpec {
    /// Loads a built-in object by name (`obj1`, `obj2`, `obj3`) or an object file by path.
    pub fn load(name_or_path: &str) -> Result<ObjectSpec> {
        if let Some((_, text)) = BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
            return ObjectSpec::from_json_str(name_or_path, text);
        }
        let path = Path::new(name_or_path);
        if !path.exists() {
            return Err(Error::invalid_found(
                "--object",
                "object",
                format!(
                    "one of {} or an existing object file",
                    builtin_names().join(", ")
                ),
                name_or_path,
            ));
        }
        if super::mesh::is_mesh_path(path) {
            return ObjectSpec::from_mesh(path);
        }
        let bytes = crate::output::read_file(path)?;
        let text = String::from_utf8(bytes).map_err(|_| Error::Json {
            path: path.to_path_buf(),
            message: "not UTF-8 text".into(),
        })?;
        ObjectSpec::from_json_str(name_or_path, &text)
    }

    /// Parses and validates an object from JSON text; `source` names it in errors.
    pub fn from_json_str(source: &str, text: &str) -> Result<ObjectSpec> {
        let f: ObjectFile = serde_json::from_str(text).map_err(|e| Error::Json {
            path: source.into(),
            message: e.to_string(),
        })?;
        if f.version != OBJECT_VERSION {
            return Err(Error::invalid_found(
                source,
                "version",
                format!("{OBJECT_VERSION}"),
                f.version,
            ));
        }
        check_mass_mu(source, f.mass, f.mu)?;
        if f.parts.is_empty() {
            return Err(Error::invalid(source, "parts", "at least one convex part"));
        }
        let mut parts = Vec::new();
        for (i, p) in f.parts.iter().enumerate() {
            parts.push(part_from_file(source, i, p)?);
        }
        let grasp = f.grasp_points.map(|g| [g.index, g.middle, g.ring, g.thumb]);
        let placement = Placement {
            x: f.placement.x,
            y: f.placement.y,
            yaw: f.placement.yaw,
        };
        let about = (f.name, f.description, f.material);
        ObjectSpec::assemble(source, about, f.mass, f.mu, parts, placement, grasp)
    }

    /// An object from a triangle mesh and its sidecar JSON (`mug.stl` + `mug.object.json`,
    /// `docs/formats.md`): convex parts by V-HACD, centred on the mesh's convex hull, grasp points found.
    pub fn from_mesh(path: &Path) -> Result<ObjectSpec> {
        let (side, parts) = super::mesh::load_mesh(path)?;
        let source = path.display().to_string();
        let side_src = super::mesh::sidecar_path(path).display().to_string();
        let p = side.placement.map_or(
            Placement {
                x: 0.0,
                y: 0.0,
                yaw: 0.0,
            },
            |p| Placement {
                x: p.x,
                y: p.y,
                yaw: p.yaw,
            },
        );
        check_finite(&side_src, "placement", &[p.x, p.y, p.yaw])?;
        let name = side.name.unwrap_or_else(|| {
            path.file_stem()
                .map_or(source.clone(), |s| s.to_string_lossy().into_owned())
        });
        let about = (name, side.description, side.material);
        ObjectSpec::assemble(&source, about, side.mass, side.mu, parts, p, None)
    }

    /// Validates the fields common to object files and meshes and computes grasp points (found when `grasp`
    /// is `None`) and their true normals.
    fn assemble(
        source: &str,
        (name, description, material): (String, String, String),
        mass: f64,
        mu: f64,
        parts: Vec<Part>,
        placement: Placement,
        grasp: Option<[[f64; 3]; 4]>,
    ) -> Result<ObjectSpec> {
        if parts.is_empty() {
            return Err(Error::invalid(source, "parts", "at least one convex part"));
        }
        check_finite(
            source,
            "placement",
            &[placement.x, placement.y, placement.yaw],
        )?;
        let (raw, grasp_source) = match grasp {
            Some(g) => (g, GraspSource::File),
            None => (
                find_grasp_points(source, &parts)?.map(|p| [p.x, p.y, p.z]),
                GraspSource::Found,
            ),
        };
        let mut grasp_points = [Point3::origin(); 4];
        let mut normals = [Vector3::zeros(); 4];
        for (k, r) in raw.iter().enumerate() {
            let field = format!("grasp_points.{}", FINGERS[k]);
            check_finite(source, &field, r)?;
            let p = Point3::new(r[0], r[1], r[2]);
            let (d, n) = union_distance(&parts, &p);
            if d.abs() > SURFACE_TOLERANCE {
                return Err(Error::invalid_found(
                    source,
                    field,
                    format!(
                        "a point on the object surface (within {} mm)",
                        SURFACE_TOLERANCE * 1e3
                    ),
                    format!(
                        "{:.1} mm {}",
                        d.abs() * 1e3,
                        if d > 0.0 { "outside" } else { "inside" }
                    ),
                ));
            }
            grasp_points[k] = p;
            normals[k] = n;
        }
        for a in 0..4 {
            for b in a + 1..4 {
                if (grasp_points[a] - grasp_points[b]).norm() < 0.01 {
                    return Err(Error::invalid(
                        source,
                        format!("grasp_points.{}", FINGERS[b]),
                        format!(
                            "a point at least 10 mm from grasp_points.{}{}",
                            FINGERS[a],
                            match grasp_source {
                                GraspSource::File => "",
                                GraspSource::Found =>
                                    " (found on the geometry: the object is too small)",
                            }
                        ),
                    ));
                }
            }
        }
        Ok(ObjectSpec {
            name,
            description,
            material,
            mass,
            mu,
            parts,
            placement,
            grasp_points,
            grasp_source,
            normals,
            source: source.to_string(),
        })
    }

    /// Pose of the object frame in the world when placed on the table (table top at z = 0).
    pub fn world_pose(&self) -> Isometry3<f64> {
        let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.placement.yaw);
        let flat = Isometry3::from_parts(
            Translation3::new(self.placement.x, self.placement.y, 0.0),
            rot,
        );
        let lowest = self
            .parts
            .iter()
            .map(|p| p.min_z(&flat))
            .fold(f64::INFINITY, f64::min);
        Isometry3::from_parts(
            Translation3::new(self.placement.x, self.placement.y, -lowest),
            rot,
        )
    }

    /// Signed distance (m) from the object surface (negative inside) and the outward normal, object frame.
    pub fn signed_distance(&self, p: &Point3<f64>) -> (f64, Vector3<f64>) {
        union_distance(&self.parts, p)
    }

    /// Mid-range centre of the grasp points (the paper's modified eq. 1a), object frame.
    pub fn grasp_centre(&self) -> Point3<f64> {
        mid_range(&self.grasp_points)
    }

    /// Angle (rad) between the force toward the grasp centre and the inward normal at each grasp point: what
    /// the exploration has to discover (0 would leave nothing to explore).
    pub fn centre_force_deviation(&self) -> [f64; 4] {
        let c = self.grasp_centre();
        std::array::from_fn(|k| {
            let f = (c - self.grasp_points[k]).normalize();
            f.dot(&-self.normals[k]).clamp(-1.0, 1.0).acos()
        })
    }
}

/// Largest extent (m) of the parts along the unit direction `dir` (object frame): the support value.
pub fn support(parts: &[Part], dir: &Vector3<f64>) -> f64 {
    // The rotation that takes `dir` to -z turns "largest along dir" into "lowest z".
    let rot = UnitQuaternion::rotation_between(dir, &-Vector3::z()).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    });
    let pose = Isometry3::from_parts(Translation3::identity(), rot);
    -parts
        .iter()
        .map(|p| p.min_z(&pose))
        .fold(f64::INFINITY, f64::min)
}

/// Axis-aligned bounds `(min, max)` of the parts (object frame, m).
pub fn bounds(parts: &[Part]) -> (Point3<f64>, Point3<f64>) {
    let hi = Vector3::from_fn(|i, _| support(parts, &Vector3::ith(i, 1.0)));
    let lo = Vector3::from_fn(|i, _| -support(parts, &Vector3::ith(i, -1.0)));
    (Point3::from(lo), Point3::from(hi))
}

/// First point where the ray `origin + t dir` (unit `dir`, `0 <= t <= t_max`) meets the union of the parts, by
/// sphere tracing on the signed distance (a lower bound of the Euclidean distance outside, so no step
/// crosses the surface); `None` if it misses.
pub fn ray_cast(
    parts: &[Part],
    origin: &Point3<f64>,
    dir: &Vector3<f64>,
    t_max: f64,
) -> Option<Point3<f64>> {
    const HIT: f64 = 1e-9;
    let mut t = 0.0;
    for _ in 0..100_000 {
        let p = origin + dir * t;
        let d = union_distance(parts, &p).0;
        if d <= HIT {
            return Some(p);
        }
        t += d.max(HIT);
        if t > t_max {
            return None;
        }
    }
    None
}

/// The programmed pre-grasp shape's contacts on an object without grasp points: each finger closes
/// horizontally from outside toward the vertical axis through the object's centre (mid-range of its bounds in
/// x and y) at its azimuth ([`FINGER_AZIMUTHS`]), at half the object's height (at least [`MIN_CONTACT_HEIGHT`]
/// above the table); the first touch on the union of the parts is its grasp point (object frame).
pub fn find_grasp_points(source: &str, parts: &[Part]) -> Result<[Point3<f64>; 4]> {
    let (lo, hi) = bounds(parts);
    let height = hi.z - lo.z;
    if height < MIN_CONTACT_HEIGHT + 0.005 {
        return Err(Error::invalid_found(
            source,
            "parts",
            format!(
                "an object at least {:.0} mm high for the pre-grasp to find its grasp points (or `grasp_points`)",
                (MIN_CONTACT_HEIGHT + 0.005) * 1e3
            ),
            format!("{:.1} mm", height * 1e3),
        ));
    }
    let z = (lo.z + height / 2.0).max(lo.z + MIN_CONTACT_HEIGHT);
    let axis = Point3::new((lo.x + hi.x) / 2.0, (lo.y + hi.y) / 2.0, z);
    let reach = (hi.x - lo.x).hypot(hi.y - lo.y) + 0.01;
    let mut found = [Point3::origin(); 4];
    for (k, a) in FINGER_AZIMUTHS.iter().enumerate() {
        let out = Vector3::new(a.cos(), a.sin(), 0.0);
        let hit = ray_cast(parts, &(axis + out * reach), &-out, 2.0 * reach).ok_or_else(|| {
            Error::invalid(
                source,
                "parts",
                format!(
                    "a surface at the {} finger's azimuth ({:.0} deg) at height {:.1} mm for the pre-grasp (or `grasp_points`)",
                    FINGERS[k],
                    a.to_degrees(),
                    (z - lo.z) * 1e3
                ),
            )
        })?;
        found[k] = hit;
    }
    let width = found[1].x - found[3].x;
    let (w_lo, w_hi) = GRASP_WIDTH_RANGE;
    if !(w_lo..=w_hi).contains(&width) {
        return Err(Error::invalid_found(
            source,
            "parts",
            format!(
                "an object {:.0}-{:.0} mm wide between the thumb's and the middle finger's contacts (the hand's reach)",
                w_lo * 1e3,
                w_hi * 1e3
            ),
            format!("{:.1} mm", width * 1e3),
        ));
    }
    Ok(found)
}

/// Checks an object's mass (kg, > 0) and friction coefficient (in (0, 3]).
pub fn check_mass_mu(source: &str, mass: f64, mu: f64) -> Result<()> {
    check_finite(source, "mass", &[mass])?;
    if mass <= 0.0 {
        return Err(Error::invalid_found(
            source,
            "mass",
            "a positive mass (kg)",
            mass,
        ));
    }
    check_finite(source, "mu", &[mu])?;
    if !(mu > 0.0 && mu <= 3.0) {
        return Err(Error::invalid_found(
            source,
            "mu",
            "a friction coefficient in (0, 3]",
            mu,
        ));
    }
    Ok(())
}

/// Mid-range centre of points (paper's modified eq. 1a): per axis, (max + min) / 2.
pub fn mid_range(points: &[Point3<f64>]) -> Point3<f64> {
    Point3::from(Vector3::from_fn(|j, _| {
        let hi = points
            .iter()
            .map(|p| p[j])
            .fold(f64::NEG_INFINITY, f64::max);
        let lo = points.iter().map(|p| p[j]).fold(f64::INFINITY, f64::min);
        (hi + lo) / 2.0
    }))
}

fn union_distance(parts: &[Part], p: &Point3<f64>) -> (f64, Vector3<f64>) {
    // Union of parts: the smallest signed distance. A point on one part's face but inside another part is
    // inside the union (negative), as it should be.
    parts.iter().map(|part| part.signed_distance(p)).fold(
        (f64::INFINITY, Vector3::zeros()),
        |a, b| if b.0 < a.0 { b } else { a },
    )
}

fn rpy_pose(position: &[f64; 3], rpy: &[f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(position[0], position[1], position[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

fn part_from_file(source: &str, i: usize, p: &PartFile) -> Result<Part> {
    let field = |f: &str| format!("parts[{i}].{f}");
    match p {
        PartFile::Box {
            half_extents,
            position,
            rpy,
        } => {
            check_finite(source, &field("half_extents"), half_extents)?;
            check_finite(source, &field("position"), position)?;
            check_finite(source, &field("rpy"), rpy)?;
            if half_extents.iter().any(|h| *h <= 0.0) {
                return Err(Error::invalid_found(
                    source,
                    field("half_extents"),
                    "three positive half extents (m)",
                    format!("{half_extents:?}"),
                ));
            }
            Ok(Part::Box {
                half_extents: Vector3::from(*half_extents),
                pose: rpy_pose(position, rpy),
            })
        }
        PartFile::Cylinder {
            radius,
            half_height,
            position,
            rpy,
        } => {
            check_finite(source, &field("radius"), &[*radius])?;
            check_finite(source, &field("half_height"), &[*half_height])?;
            check_finite(source, &field("position"), position)?;
            check_finite(source, &field("rpy"), rpy)?;
            if *radius <= 0.0 {
                return Err(Error::invalid_found(
                    source,
                    field("radius"),
                    "a positive radius (m)",
                    radius,
                ));
            }
            if *half_height <= 0.0 {
                return Err(Error::invalid_found(
                    source,
                    field("half_height"),
                    "a positive half height (m)",
                    half_height,
                ));
            }
            Ok(Part::Cylinder {
                radius: *radius,
                half_height: *half_height,
                pose: rpy_pose(position, rpy),
            })
        }
        PartFile::Hull { points } => {
            if points.len() > MAX_HULL_POINTS {
                return Err(Error::invalid_found(
                    source,
                    field("points"),
                    format!("at most {MAX_HULL_POINTS} hull points"),
                    points.len(),
                ));
            }
            for (j, q) in points.iter().enumerate() {
                check_finite(source, &field(&format!("points[{j}]")), q)?;
            }
            let pts: Vec<Point3<f64>> = points
                .iter()
                .map(|q| Point3::new(q[0], q[1], q[2]))
                .collect();
            let planes = hull_planes(&pts).ok_or_else(|| {
                Error::invalid(
                    source,
                    field("points"),
                    "at least 4 points spanning a volume (not coplanar, not collinear, > 1 mm thick)",
                )
            })?;
            Ok(Part::Hull {
                points: pts,
                planes,
            })
        }
    }
}

/// Face planes `(n, d)` of a convex hull given by its outer triangles (`n . x <= d` inside), oriented away
/// from the hull's vertex mean, coplanar triangles merged.
pub fn hull_planes_of_triangles(
    points: &[Point3<f64>],
    triangles: &[[u32; 3]],
) -> Vec<(Vector3<f64>, f64)> {
    let mean =
        points.iter().fold(Vector3::zeros(), |m, p| m + p.coords) / points.len().max(1) as f64;
    let mut planes: Vec<(Vector3<f64>, f64)> = Vec::new();
    for t in triangles {
        let [a, b, c] = t.map(|i| points[i as usize]);
        let Some(mut n) = (b - a).cross(&(c - a)).try_normalize(1e-18) else {
            continue;
        };
        let mut d = n.dot(&a.coords);
        if n.dot(&mean) > d {
            n = -n;
            d = -d;
        }
        if !planes
            .iter()
            .any(|(m, e)| (m - n).norm() < 1e-6 && (e - d).abs() < 1e-8)
        {
            planes.push((n, d));
        }
    }
    planes
}

/// Face planes `(n, d)` of the convex hull of `pts` (`n . x <= d` inside), or `None` for degenerate input
/// (fewer than 4 points, or all points within 1 mm of a plane). Exact for up to 32 points (every triple of
/// points), from parry3d's hull above.
fn hull_planes(pts: &[Point3<f64>]) -> Option<Vec<(Vector3<f64>, f64)>> {
    const THICK: f64 = 1e-3;
    if pts.len() < 4 {
        return None;
    }
    // Degeneracy: the farthest point from the best plane through three well-spread points.
    let p0 = pts[0];
    let p1 = *pts
        .iter()
        .max_by(|a, b| (*a - p0).norm().total_cmp(&(*b - p0).norm()))?;
    let e = (p1 - p0).try_normalize(1e-9)?;
    let off_line = |q: &Point3<f64>| {
        let v = q - p0;
        (v - e * v.dot(&e)).norm()
    };
    let p2 = *pts
        .iter()
        .max_by(|a, b| off_line(a).total_cmp(&off_line(b)))?;
    if off_line(&p2) < THICK {
        return None;
    }
    let n = (p1 - p0).cross(&(p2 - p0)).try_normalize(1e-12)?;
    let thick = pts
        .iter()
        .map(|q| (q - p0).dot(&n).abs())
        .fold(0.0, f64::max);
    if thick < THICK {
        return None;
    }
    if pts.len() > EXACT_HULL_POINTS {
        let f32s: Vec<rapier3d::parry::math::Vector> = pts
            .iter()
            .map(|p| rapier3d::parry::math::Vector::new(p.x as f32, p.y as f32, p.z as f32))
            .collect();
        let (v, t) = rapier3d::parry::transformation::try_convex_hull(&f32s).ok()?;
        let v: Vec<Point3<f64>> = v
            .iter()
            .map(|q| Point3::new(q.x as f64, q.y as f64, q.z as f64))
            .collect();
        return Some(hull_planes_of_triangles(&v, &t));
    }
    // Faces: planes through triples with every point on one side (small n; O(n^4) is fine).
    let tol = 1e-9;
    let mut planes: Vec<(Vector3<f64>, f64)> = Vec::new();
    for a in 0..pts.len() {
        for b in a + 1..pts.len() {
            for c in b + 1..pts.len() {
                let Some(mut n) = (pts[b] - pts[a])
                    .cross(&(pts[c] - pts[a]))
                    .try_normalize(1e-12)
                else {
                    continue;
                };
                let mut d = n.dot(&pts[a].coords);
                let (mut above, mut below) = (false, false);
                for q in pts {
                    let s = n.dot(&q.coords) - d;
                    above |= s > tol;
                    below |= s < -tol;
                }
                if above && below {
                    continue;
                }
                if above {
                    n = -n;
                    d = -d;
                }
                if !planes
                    .iter()
                    .any(|(m, e)| (m - n).norm() < 1e-7 && (e - d).abs() < 1e-9)
                {
                    planes.push((n, d));
                }
            }
        }
    }
    Some(planes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base() -> serde_json::Value {
        serde_json::json!({
            "version": 1, "name": "cube", "mass": 0.1, "mu": 0.5,
            "parts": [{"type": "box", "half_extents": [0.03, 0.03, 0.03]}],
            "placement": {"x": 0.0, "y": 0.0},
            "grasp_points": {"index": [0.03, 0.02, 0.0], "middle": [0.03, 0.0, 0.0],
                             "ring": [0.03, -0.02, 0.0], "thumb": [-0.03, 0.0, 0.0]}
        })
    }

    fn parse(v: &serde_json::Value) -> Result<ObjectSpec> {
        ObjectSpec::from_json_str("test.json", &v.to_string())
    }

    #[test]
    fn builtins_load_with_normals_and_deviations() {
        for name in builtin_names() {
            let o = ObjectSpec::load(name).unwrap();
            let dev = o.centre_force_deviation();
            let cone = o.mu.atan();
            // something to explore: at least one finger outside the cone, every deviation within reach
            assert!(
                dev.iter().any(|d| *d > cone + 2f64.to_radians()),
                "{name}: {dev:?} vs cone {cone}"
            );
            assert!(
                dev.iter().all(|d| *d < 45f64.to_radians()),
                "{name}: {dev:?}"
            );
            for n in o.normals {
                assert!((n.norm() - 1.0).abs() < 1e-9);
            }
            // resting on the table
            let pose = o.world_pose();
            let lowest = o
                .parts
                .iter()
                .map(|p| p.min_z(&pose))
                .fold(f64::INFINITY, f64::min);
            assert!(lowest.abs() < 1e-12);
        }
    }

    #[test]
    fn box_normals_from_geometry() {
        let o = parse(&base()).unwrap();
        assert!((o.normals[0] - Vector3::x()).norm() < 1e-12);
        assert!((o.normals[3] + Vector3::x()).norm() < 1e-12);
        assert!((o.world_pose().translation.z - 0.03).abs() < 1e-12);
    }

    #[test]
    fn bad_objects_are_named_errors() {
        let mut v = base();
        v["mass"] = serde_json::json!(-1.0);
        let e = parse(&v).unwrap_err().to_string();
        assert!(e.contains("mass") && e.contains("positive"), "{e}");

        let mut v = base();
        v.as_object_mut().unwrap().remove("mu");
        let e = parse(&v).unwrap_err();
        assert!(e.to_string().contains("mu"), "{e}");
        assert_eq!(e.exit_code(), 2);

        let mut v = base();
        v["grasp_points"]["ring"] = serde_json::json!([0.04, -0.02, 0.0]);
        let e = parse(&v).unwrap_err().to_string();
        assert!(
            e.contains("grasp_points.ring") && e.contains("surface"),
            "{e}"
        );

        let mut v = base();
        v["parts"] = serde_json::json!([{"type": "hull", "points": [[0,0,0],[0.05,0,0],[0,0.05,0],[0.05,0.05,0.0002]]}]);
        let e = parse(&v).unwrap_err().to_string();
        assert!(
            e.contains("parts[0].points") && e.contains("coplanar"),
            "{e}"
        );

        let text = base().to_string().replace("0.1,", "NaN,");
        assert!(ObjectSpec::from_json_str("t.json", &text).is_err());
        let mut v = base();
        v["version"] = serde_json::json!(2);
        assert!(parse(&v).unwrap_err().to_string().contains("version"));
        assert!(ObjectSpec::load("no-such-object").is_err());
    }

    #[test]
    fn grasp_points_found_on_the_geometry_without_the_field() {
        let mut v = base();
        v.as_object_mut().unwrap().remove("grasp_points");
        let o = parse(&v).unwrap();
        assert_eq!(o.grasp_source, GraspSource::Found);
        // a 6 cm cube centred at the origin: fingers on the +x face at +-30 deg, thumb on the -x face, mid-height
        let t = std::f64::consts::FRAC_PI_6.tan() * 0.03;
        let want = [
            Point3::new(0.03, t, 0.0),
            Point3::new(0.03, 0.0, 0.0),
            Point3::new(0.03, -t, 0.0),
            Point3::new(-0.03, 0.0, 0.0),
        ];
        for (k, w) in want.iter().enumerate() {
            assert!(
                (o.grasp_points[k] - w).norm() < 1e-6,
                "{k}: {}",
                o.grasp_points[k]
            );
        }
        assert!((o.normals[0] - Vector3::x()).norm() < 1e-12);
        assert!((o.normals[3] + Vector3::x()).norm() < 1e-12);
        // the file's points when given
        assert_eq!(parse(&base()).unwrap().grasp_source, GraspSource::File);
    }

    #[test]
    fn found_points_on_an_off_centre_cylinder_and_bounds() {
        let mut v = base();
        v.as_object_mut().unwrap().remove("grasp_points");
        v["parts"] = serde_json::json!([{"type": "cylinder", "radius": 0.035, "half_height": 0.04,
            "position": [0.2, -0.1, 0.5]}]);
        let o = parse(&v).unwrap();
        let (lo, hi) = bounds(&o.parts);
        assert!(
            (lo - Point3::new(0.165, -0.135, 0.46)).norm() < 1e-12,
            "{lo}"
        );
        assert!(
            (hi - Point3::new(0.235, -0.065, 0.54)).norm() < 1e-12,
            "{hi}"
        );
        for (k, a) in FINGER_AZIMUTHS.iter().enumerate() {
            let want = Point3::new(0.2 + 0.035 * a.cos(), -0.1 + 0.035 * a.sin(), 0.5);
            assert!((o.grasp_points[k] - want).norm() < 1e-6, "{k}");
            assert!((o.normals[k] - Vector3::new(a.cos(), a.sin(), 0.0)).norm() < 1e-6);
        }
    }

    #[test]
    fn objects_the_pre_grasp_cannot_take_are_named_errors() {
        let mut v = base();
        v.as_object_mut().unwrap().remove("grasp_points");
        v["parts"] = serde_json::json!([{"type": "box", "half_extents": [0.1, 0.03, 0.03]}]);
        let e = parse(&v).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        let e = e.to_string();
        assert!(
            e.contains("test.json") && e.contains("wide") && e.contains("200.0 mm"),
            "{e}"
        );
        v["parts"] = serde_json::json!([{"type": "box", "half_extents": [0.03, 0.03, 0.005]}]);
        let e = parse(&v).unwrap_err().to_string();
        assert!(e.contains("high") && e.contains("10.0 mm"), "{e}");
        v["parts"] = serde_json::json!([{"type": "box", "half_extents": [0.012, 0.012, 0.03]}]);
        let e = parse(&v).unwrap_err().to_string();
        assert!(e.contains("wide") || e.contains("too small"), "{e}");
    }

    #[test]
    fn cylinder_part_distance() {
        let mut v = base();
        v["parts"] = serde_json::json!([{"type": "cylinder", "radius": 0.03, "half_height": 0.03}]);
        v["grasp_points"] = serde_json::json!({"index": [0.03, 0.0, 0.0], "middle": [0.0, 0.03, 0.0],
            "ring": [0.0, -0.03, 0.0], "thumb": [-0.03, 0.0, 0.0]});
        let o = parse(&v).unwrap();
        assert!((o.normals[1] - Vector3::y()).norm() < 1e-12);
        let (d, n) = o.signed_distance(&Point3::new(0.0, 0.0, 0.04));
        assert!((d - 0.01).abs() < 1e-12 && (n - Vector3::z()).norm() < 1e-12);
    }
}
