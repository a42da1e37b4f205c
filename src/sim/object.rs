//! Objects as data: a rigid body of convex parts, its mass and friction, where it stands on the table and
//! where the pre-grasp puts the four fingertips (given in the file, or found on the geometry by the
//! programmed pre-grasp shape). The true surface normal at each grasp point is computed from the geometry
//! (ground truth for evaluating exploration). Format: `docs/objects.md`.

use crate::error::{check_finite, Error, Result};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::Deserialize;
use std::path::Path;

mod geometry;
pub use geometry::{bounds, hull_planes_of_triangles, ray_cast, support};
use geometry::{hull_planes, union_distance};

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
        if let Some(message) = crate::kind::mismatch(&bytes, crate::kind::FileKind::Object) {
            return Err(Error::Json {
                path: path.to_path_buf(),
                message,
            });
        }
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

#[cfg(test)]
mod tests;
