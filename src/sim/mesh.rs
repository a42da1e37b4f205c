//! Triangle meshes as objects: ASCII and binary STL, Wavefront OBJ, with a sidecar JSON for what a mesh
//! does not carry (mass, friction, scale). The mesh is validated (finite, closed, a volume, within the
//! hand's reach), centred on its convex hull's centroid and decomposed into convex parts by parry3d's V-HACD.
//! Formats: `docs/formats.md`, `docs/objects.md`.

use super::object::{hull_planes_of_triangles, Part, GRASP_WIDTH_RANGE, MIN_CONTACT_HEIGHT};
use crate::error::{check_finite, Error, Result};
use nalgebra::{Point3, Vector3};
use rapier3d::parry::math::Vector;
use rapier3d::parry::transformation::try_convex_hull;
use rapier3d::parry::transformation::vhacd::{VHACDParameters, VHACD};
use serde::Deserialize;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The sidecar format version this reader understands.
pub const SIDECAR_VERSION: u32 = 1;
/// Largest mesh file read (bytes): an ASCII STL of [`MAX_TRIANGLES`] triangles fits.
pub const MAX_FILE_BYTES: u64 = 64 << 20;
/// Largest number of triangles of a mesh.
pub const MAX_TRIANGLES: usize = 200_000;
/// Smallest enclosed volume (m^3) of a mesh: 1 cm^3.
pub const MIN_VOLUME: f64 = 1e-6;
/// Largest object height (m) the hand's approach from above handles.
pub const MAX_HEIGHT: f64 = 0.2;
/// Most convex parts of a decomposed mesh.
pub const MAX_PARTS: u32 = 16;
/// Most points of one convex part (a part with more is simplified to a coarser hull).
pub const MAX_PART_POINTS: usize = 256;

/// Whether `path` names a triangle mesh by its extension (`.stl`, `.obj`, any case).
pub fn is_mesh_path(path: &Path) -> bool {
    mesh_kind(path).is_some()
}

#[derive(Clone, Copy)]
enum MeshKind {
    Stl,
    Obj,
}

fn mesh_kind(path: &Path) -> Option<MeshKind> {
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    match ext.as_str() {
        "stl" => Some(MeshKind::Stl),
        "obj" => Some(MeshKind::Obj),
        _ => None,
    }
}

/// Length unit of a mesh's coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scale {
    /// Millimetres.
    Mm,
    /// Metres.
    M,
}

impl Scale {
    /// Metres per mesh unit.
    pub fn factor(self) -> f64 {
        match self {
            Scale::Mm => 1e-3,
            Scale::M => 1.0,
        }
    }
}

/// The sidecar JSON beside a mesh (`mug.stl` -> `mug.object.json`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sidecar {
    /// Format version ([`SIDECAR_VERSION`]).
    pub version: u32,
    /// Object name (default: the mesh file's stem).
    #[serde(default)]
    pub name: Option<String>,
    /// What it looks like.
    #[serde(default)]
    pub description: String,
    /// Surface material.
    #[serde(default)]
    pub material: String,
    /// Mass (kg).
    pub mass: f64,
    /// Friction coefficient.
    pub mu: f64,
    /// Unit of the mesh coordinates.
    pub scale: Scale,
    /// Placement on the table (default: x = y = yaw = 0).
    #[serde(default)]
    pub placement: Option<SidecarPlacement>,
}

/// Where the object stands on the table.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SidecarPlacement {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// yaw (rad).
    #[serde(default)]
    pub yaw: f64,
}

/// A closed triangle mesh (m), vertices welded.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TriMesh {
    /// Vertices.
    pub vertices: Vec<Point3<f64>>,
    /// Triangles (vertex indices).
    pub triangles: Vec<[u32; 3]>,
}

/// The sidecar path of a mesh: `dir/mug.stl` -> `dir/mug.object.json`.
pub fn sidecar_path(mesh: &Path) -> PathBuf {
    mesh.with_extension("object.json")
}

/// Reads a mesh object: the mesh, its sidecar, validation, centring and convex decomposition. Returns the
/// sidecar and the convex parts (object frame: the hull's centroid at the origin).
pub fn load_mesh(path: &Path) -> Result<(Sidecar, Vec<Part>)> {
    let src = path.display().to_string();
    let side = sidecar_path(path);
    if !side.exists() {
        return Err(Error::invalid(
            &src,
            "sidecar",
            format!(
                "a sidecar file {} with `version` ({SIDECAR_VERSION}), `mass` (kg), `mu` and `scale` (\"mm\" or \"m\") (docs/formats.md)",
                side.display()
            ),
        ));
    }
    let sidecar: Sidecar = crate::output::read_json_of(&side, crate::kind::FileKind::MeshSidecar)?;
    let side_src = side.display().to_string();
    if sidecar.version != SIDECAR_VERSION {
        return Err(Error::invalid_found(
            &side_src,
            "version",
            format!("{SIDECAR_VERSION}"),
            sidecar.version,
        ));
    }
    super::object::check_mass_mu(&side_src, sidecar.mass, sidecar.mu)?;
    let len = std::fs::metadata(path)
        .map_err(|e| Error::io(path, e))?
        .len();
    if len > MAX_FILE_BYTES {
        return Err(Error::invalid_found(
            &src,
            "size",
            format!("a mesh file of at most {} MiB", MAX_FILE_BYTES >> 20),
            format!("{:.1} MiB", len as f64 / (1 << 20) as f64),
        ));
    }
    let bytes = crate::output::read_file(path)?;
    let raw = match mesh_kind(path) {
        Some(MeshKind::Stl) => parse_stl(&src, &bytes)?,
        Some(MeshKind::Obj) => parse_obj(&src, &bytes)?,
        None => {
            return Err(Error::invalid(
                &src,
                "extension",
                "a mesh file ending in .stl or .obj",
            ))
        }
    };
    let mesh = validate(&src, raw, sidecar.scale.factor())?;
    let parts = decompose(&src, &mesh)?;
    Ok((sidecar, parts))
}

/// Parses an STL file, binary (80-byte header, triangle count, 50 bytes per triangle) or ASCII
/// (`solid ... facet ... vertex x y z ...`); vertices welded where their coordinates are equal.
pub fn parse_stl(src: &str, bytes: &[u8]) -> Result<TriMesh> {
    let binary_len = |n: u32| 84 + 50 * n as u64;
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]);
        if binary_len(n) == bytes.len() as u64 {
            check_count(src, n as usize)?;
            let mut w = Welder::default();
            for t in 0..n as usize {
                let f = &bytes[84 + 50 * t + 12..84 + 50 * t + 48];
                let c: Vec<f64> = f
                    .chunks_exact(4)
                    .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64)
                    .collect();
                w.triangle(
                    src,
                    t,
                    [[c[0], c[1], c[2]], [c[3], c[4], c[5]], [c[6], c[7], c[8]]],
                )?;
            }
            return Ok(w.mesh);
        }
    }
    let text = std::str::from_utf8(bytes).map_err(|_| {
        Error::invalid(
            src,
            "format",
            "a binary STL (84 + 50 x triangle-count bytes) or an ASCII STL (UTF-8 text starting with `solid`)",
        )
    })?;
    if !text.trim_start().starts_with("solid") {
        return Err(Error::invalid(
            src,
            "format",
            "a binary STL (84 + 50 x triangle-count bytes) or an ASCII STL (starting with `solid`)",
        ));
    }
    let mut w = Welder::default();
    let mut corners: Vec<[f64; 3]> = Vec::with_capacity(3);
    let mut tokens = text.split_whitespace();
    while let Some(tok) = tokens.next() {
        if tok != "vertex" {
            continue;
        }
        let t = w.mesh.triangles.len();
        let mut v = [0.0; 3];
        for c in &mut v {
            *c = tokens
                .next()
                .and_then(|s| s.parse::<f64>().ok())
                .ok_or_else(|| {
                    Error::invalid(
                        src,
                        format!("facet {t}"),
                        "`vertex` followed by three numbers",
                    )
                })?;
        }
        corners.push(v);
        if corners.len() == 3 {
            check_count(src, t + 1)?;
            w.triangle(src, t, [corners[0], corners[1], corners[2]])?;
            corners.clear();
        }
    }
    if !corners.is_empty() {
        return Err(Error::invalid(src, "facets", "three vertices per facet"));
    }
    Ok(w.mesh)
}

/// Parses a Wavefront OBJ file: `v x y z` vertices and `f` faces (`i`, `i/t`, `i/t/n`, `i//n`, negative
/// indices relative to the end), polygons split into triangle fans; other statements are ignored.
pub fn parse_obj(src: &str, bytes: &[u8]) -> Result<TriMesh> {
    let text = std::str::from_utf8(bytes)
        .map_err(|_| Error::invalid(src, "format", "a Wavefront OBJ text file (UTF-8)"))?;
    let mut mesh = TriMesh {
        vertices: Vec::new(),
        triangles: Vec::new(),
    };
    for (ln, line) in text.lines().enumerate() {
        let field = || format!("line {}", ln + 1);
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<f64> = it.take(3).filter_map(|s| s.parse().ok()).collect();
                if c.len() != 3 {
                    return Err(Error::invalid(src, field(), "`v x y z` with three numbers"));
                }
                check_finite(src, &field(), &c)?;
                mesh.vertices.push(Point3::new(c[0], c[1], c[2]));
            }
            Some("f") => {
                let n = mesh.vertices.len() as i64;
                let mut idx = Vec::new();
                for s in it {
                    let i: i64 = s
                        .split('/')
                        .next()
                        .and_then(|s| s.parse().ok())
                        .ok_or_else(|| Error::invalid(src, field(), "face vertex indices"))?;
                    let i = if i < 0 { n + i } else { i - 1 };
                    if !(0..n).contains(&i) {
                        return Err(Error::invalid_found(
                            src,
                            field(),
                            format!("vertex indices of the {n} vertices defined so far"),
                            s,
                        ));
                    }
                    idx.push(i as u32);
                }
                if idx.len() < 3 {
                    return Err(Error::invalid(
                        src,
                        field(),
                        "a face of at least 3 vertices",
                    ));
                }
                for k in 1..idx.len() - 1 {
                    check_count(src, mesh.triangles.len() + 1)?;
                    mesh.triangles.push([idx[0], idx[k], idx[k + 1]]);
                }
            }
            _ => {}
        }
    }
    Ok(mesh)
}

fn check_count(src: &str, n: usize) -> Result<()> {
    if n > MAX_TRIANGLES {
        return Err(Error::invalid_found(
            src,
            "triangles",
            format!("at most {MAX_TRIANGLES} triangles"),
            if n == MAX_TRIANGLES + 1 {
                "more".to_string()
            } else {
                n.to_string()
            },
        ));
    }
    Ok(())
}

/// Merges STL corners with equal coordinates into one vertex.
#[derive(Default)]
struct Welder {
    mesh: TriMesh,
    index: HashMap<[u64; 3], u32>,
}

impl Welder {
    fn triangle(&mut self, src: &str, t: usize, c: [[f64; 3]; 3]) -> Result<()> {
        let mut tri = [0u32; 3];
        for (k, v) in c.iter().enumerate() {
            check_finite(src, &format!("facet {t} vertex {k}"), v)?;
            // +0.0 for -0.0, so that the two weld
            let key = v.map(|x| (x + 0.0).to_bits());
            let next = self.mesh.vertices.len() as u32;
            tri[k] = *self.index.entry(key).or_insert_with(|| {
                self.mesh.vertices.push(Point3::new(v[0], v[1], v[2]));
                next
            });
        }
        self.mesh.triangles.push(tri);
        Ok(())
    }
}

/// Scales (`factor` m per unit) and checks a mesh: at least 4 triangles, no repeated corner, every edge shared by
/// exactly two triangles (closed), an enclosed volume of at least [`MIN_VOLUME`], a size within the hand's
/// reach.
pub fn validate(src: &str, mut mesh: TriMesh, factor: f64) -> Result<TriMesh> {
    if mesh.triangles.len() < 4 {
        return Err(Error::invalid_found(
            src,
            "triangles",
            "a closed mesh of at least 4 triangles",
            mesh.triangles.len(),
        ));
    }
    for p in &mut mesh.vertices {
        *p = Point3::from(p.coords * factor);
    }
    let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
            return Err(Error::invalid(
                src,
                format!("triangle {t}"),
                "three distinct vertices (the triangle is degenerate)",
            ));
        }
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    if let Some(((a, b), n)) = edges.iter().filter(|(_, n)| **n != 2).min() {
        let (pa, pb) = (mesh.vertices[*a as usize], mesh.vertices[*b as usize]);
        return Err(Error::invalid_found(
            src,
            "edges",
            "a closed (watertight) mesh: every edge shared by exactly two triangles",
            format!(
                "an edge in {n} triangle(s), from ({:.4}, {:.4}, {:.4}) to ({:.4}, {:.4}, {:.4}) m",
                pa.x, pa.y, pa.z, pb.x, pb.y, pb.z
            ),
        ));
    }
    let volume: f64 = mesh
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| mesh.vertices[i as usize].coords);
            a.dot(&b.cross(&c)) / 6.0
        })
        .sum();
    if volume.abs() < MIN_VOLUME {
        return Err(Error::invalid_found(
            src,
            "volume",
            format!(
                "an enclosed volume of at least {:.0} cm^3 (check `scale`)",
                MIN_VOLUME * 1e6
            ),
            format!("{:.3} cm^3", volume.abs() * 1e6),
        ));
    }
    let lo = mesh
        .vertices
        .iter()
        .fold(Vector3::repeat(f64::INFINITY), |m, p| m.inf(&p.coords));
    let hi = mesh
        .vertices
        .iter()
        .fold(Vector3::repeat(f64::NEG_INFINITY), |m, p| m.sup(&p.coords));
    let size = hi - lo;
    let (w_lo, w_hi) = GRASP_WIDTH_RANGE;
    let h_lo = MIN_CONTACT_HEIGHT + 0.005;
    let reachable = (w_lo..=w_hi).contains(&size.x)
        && (w_lo..=w_hi).contains(&size.y)
        && (h_lo..=MAX_HEIGHT).contains(&size.z);
    if !reachable {
        return Err(Error::invalid_found(
            src,
            "size",
            format!(
                "an object the hand can reach: {:.0}-{:.0} mm along x and y, {:.0}-{:.0} mm high (check `scale`)",
                w_lo * 1e3,
                w_hi * 1e3,
                h_lo * 1e3,
                MAX_HEIGHT * 1e3
            ),
            format!(
                "{:.1} x {:.1} x {:.1} mm",
                size.x * 1e3,
                size.y * 1e3,
                size.z * 1e3
            ),
        ));
    }
    Ok(mesh)
}

fn to_parry(p: &Point3<f64>) -> Vector {
    Vector::new(p.x as f32, p.y as f32, p.z as f32)
}

fn from_parry(v: &Vector) -> Point3<f64> {
    Point3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// Volume centroid of a closed triangle surface (divergence theorem over tetrahedra from the origin).
pub fn centroid(vertices: &[Point3<f64>], triangles: &[[u32; 3]]) -> Option<Point3<f64>> {
    let mut vol = 0.0;
    let mut moment = Vector3::zeros();
    for t in triangles {
        let [a, b, c] = t.map(|i| vertices[i as usize].coords);
        let v = a.dot(&b.cross(&c)) / 6.0;
        vol += v;
        moment += (a + b + c) * (v / 4.0);
    }
    (vol.abs() > 1e-15).then(|| Point3::from(moment / vol))
}

/// Centres the mesh on its convex hull's centroid and decomposes it into convex parts (parry3d's V-HACD,
/// exact hulls on the mesh's own triangles).
pub fn decompose(src: &str, mesh: &TriMesh) -> Result<Vec<Part>> {
    let pts: Vec<Vector> = mesh.vertices.iter().map(to_parry).collect();
    let hull_err = |e: String| {
        Error::invalid_found(
            src,
            "geometry",
            "a mesh with a convex hull of non-zero volume",
            e,
        )
    };
    let (hv, ht) = try_convex_hull(&pts).map_err(|e| hull_err(format!("{e:?}")))?;
    let hv: Vec<Point3<f64>> = hv.iter().map(from_parry).collect();
    let c = centroid(&hv, &ht).ok_or_else(|| hull_err("a flat hull".into()))?;
    let centred: Vec<Vector> = mesh
        .vertices
        .iter()
        .map(|p| to_parry(&Point3::from(p - c)))
        .collect();
    let params = VHACDParameters {
        max_convex_hulls: MAX_PARTS,
        ..Default::default()
    };
    let vhacd = VHACD::decompose(&params, &centred, &mesh.triangles, true);
    let mut hulls = vhacd.compute_exact_convex_hulls(&centred, &mesh.triangles);
    // a part with too many points: the coarser voxel hull of the same part
    let mut down = 1;
    while hulls.iter().any(|(v, _)| v.len() > MAX_PART_POINTS) && down < 64 {
        down *= 2;
        let coarse = vhacd.compute_convex_hulls(down);
        for (h, c) in hulls.iter_mut().zip(coarse) {
            if h.0.len() > MAX_PART_POINTS {
                *h = c;
            }
        }
    }
    let mut parts = Vec::new();
    for (i, (v, t)) in hulls.iter().enumerate() {
        if v.len() < 4 || t.is_empty() {
            continue;
        }
        let points: Vec<Point3<f64>> = v.iter().map(from_parry).collect();
        let planes = hull_planes_of_triangles(&points, t);
        if planes.len() < 4 {
            continue;
        }
        if points.len() > MAX_PART_POINTS {
            return Err(Error::invalid_found(
                src,
                format!("convex part {i}"),
                format!("a decomposition into parts of at most {MAX_PART_POINTS} points"),
                points.len(),
            ));
        }
        parts.push(Part::Hull { points, planes });
    }
    if parts.is_empty() {
        return Err(hull_err("no convex part from the decomposition".into()));
    }
    Ok(parts)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed box of 12 triangles, outward winding, corners at 0 and `s`.
    fn cube(s: f64) -> TriMesh {
        let vertices = (0..8)
            .map(|i| {
                Point3::new(
                    if i & 1 == 0 { 0.0 } else { s },
                    if i & 2 == 0 { 0.0 } else { s },
                    if i & 4 == 0 { 0.0 } else { s },
                )
            })
            .collect();
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let triangles = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        TriMesh {
            vertices,
            triangles,
        }
    }

    #[test]
    fn a_closed_cube_validates_with_its_volume_and_centroid() {
        let m = validate("c.stl", cube(60.0), 1e-3).unwrap();
        let c = centroid(&m.vertices, &m.triangles).unwrap();
        assert!((c - Point3::new(0.03, 0.03, 0.03)).norm() < 1e-12);
        let parts = decompose("c.stl", &m).unwrap();
        assert!(!parts.is_empty());
    }

    #[test]
    fn open_flat_and_out_of_reach_meshes_are_named_errors() {
        let mut open = cube(60.0);
        open.triangles.pop();
        let e = validate("o.stl", open, 1e-3).unwrap_err().to_string();
        assert!(e.contains("o.stl") && e.contains("watertight"), "{e}");
        let e = validate("big.stl", cube(60.0), 1.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("size") && e.contains("30-110 mm"), "{e}");
        let e = validate("tiny.stl", cube(6.0), 1e-3)
            .unwrap_err()
            .to_string();
        assert!(e.contains("volume"), "{e}");
    }
}
