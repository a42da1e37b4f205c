//! Object families for testing and benchmarking: seeded random objects of a kind (prisms with inclined
//! facets, frustums, cylinders, wedges, grooved blocks, tilted boxes, compounds), written as object files
//! without grasp points (the pre-grasp finds them). Parameter ranges: `docs/objects.md`.

use super::object::{ObjectSpec, OBJECT_VERSION};
use super::Noise;
use crate::error::{Error, Result};
use serde_json::{json, Value};
use std::f64::consts::{PI, TAU};

/// Overall size range (m): every generated object's width, depth and height lie in it.
pub const SIZE_RANGE: (f64, f64) = (0.05, 0.09);
/// Friction coefficient range.
pub const MU_RANGE: (f64, f64) = (0.2, 1.0);
/// Density range (kg/m^3): an assumption, 3-D-printed PLA parts at 15-30 % infill (PLA 1,240 kg/m^3, walls
/// included); the built-in objects correspond to 220-270 kg/m^3.
pub const DENSITY_RANGE: (f64, f64) = (200.0, 400.0);
/// Largest facet inclination (rad) of the prisms: 35 degrees from the direction toward the axis.
pub const PRISM_MAX_INCLINATION: f64 = 35.0 * PI / 180.0;
/// Material name written into the generated files.
pub const MATERIAL: &str = "PLA print";

/// An object family.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// n-facet prisms (5-9 facets) whose facets are inclined 0-35 degrees about the vertical.
    Prism,
    /// Frustums of 12-24 sides, sides inclined 5-20 degrees from vertical.
    Frustum,
    /// Cylinders.
    Cylinder,
    /// Trapezoid prisms: finger and thumb faces inclined 0-25 degrees from vertical.
    Wedge,
    /// Blocks with a horizontal V-groove along the finger and the thumb faces (a box and four wedges).
    Grooved,
    /// Boxes turned 10-25 degrees about y and cut flat at top and bottom (parallelepipeds), yaw +-20 degrees.
    TiltedBox,
    /// Two side-by-side blocks of different widths with a cylinder on top.
    Compound,
}

/// Every family, in the order `all` cycles through them.
pub const FAMILIES: [Family; 7] = [
    Family::Prism,
    Family::Frustum,
    Family::Cylinder,
    Family::Wedge,
    Family::Grooved,
    Family::TiltedBox,
    Family::Compound,
];

impl Family {
    /// Its name on the command line and in file names.
    pub fn as_str(self) -> &'static str {
        match self {
            Family::Prism => "prism",
            Family::Frustum => "frustum",
            Family::Cylinder => "cylinder",
            Family::Wedge => "wedge",
            Family::Grooved => "grooved",
            Family::TiltedBox => "tilted-box",
            Family::Compound => "compound",
        }
    }
}

/// What `--family` selects: one family or all of them in turn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Selection {
    /// One family.
    One(Family),
    /// Object i is of family `FAMILIES[i % 7]`.
    All,
}

impl std::str::FromStr for Selection {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        if s == "all" {
            return Ok(Selection::All);
        }
        FAMILIES
            .iter()
            .find(|f| f.as_str() == s)
            .map(|f| Selection::One(*f))
            .ok_or_else(|| {
                let names: Vec<&str> = FAMILIES.iter().map(|f| f.as_str()).collect();
                Error::invalid_found(
                    "--family",
                    "family",
                    format!("one of {}, all", names.join(", ")),
                    s,
                )
            })
    }
}

impl Selection {
    /// The family of object `i`.
    pub fn family(self, i: usize) -> Family {
        match self {
            Selection::One(f) => f,
            Selection::All => FAMILIES[i % FAMILIES.len()],
        }
    }
}

/// A generated object: its file name and its object file (JSON).
#[derive(Debug, Clone)]
pub struct Generated {
    /// File name (`prism-003.json`).
    pub file: String,
    /// Its family.
    pub family: Family,
    /// The object file.
    pub json: Value,
}

fn uniform(n: &mut Noise, (lo, hi): (f64, f64)) -> f64 {
    lo + (hi - lo) * n.uniform()
}

fn sign(n: &mut Noise) -> f64 {
    if n.uniform() < 0.5 {
        -1.0
    } else {
        1.0
    }
}

fn round6(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}

fn pt(p: [f64; 3]) -> Value {
    json!([round6(p[0]), round6(p[1]), round6(p[2])])
}

/// Volume (m^3) of the convex hull of points.
fn hull_volume(points: &[[f64; 3]]) -> f64 {
    use rapier3d::parry::math::Vector;
    let v: Vec<Vector> = points
        .iter()
        .map(|p| Vector::new(p[0] as f32, p[1] as f32, p[2] as f32))
        .collect();
    let Ok((hv, ht)) = rapier3d::parry::transformation::try_convex_hull(&v) else {
        return 0.0;
    };
    let hv: Vec<nalgebra::Point3<f64>> = hv
        .iter()
        .map(|q| nalgebra::Point3::new(q.x as f64, q.y as f64, q.z as f64))
        .collect();
    ht.iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| hv[i as usize].coords);
            a.dot(&b.cross(&c)) / 6.0
        })
        .sum::<f64>()
        .abs()
}

/// One part under construction: its JSON and its volume (parts do not overlap).
struct Shape {
    parts: Vec<Value>,
    volume: f64,
    description: String,
}

impl Shape {
    fn new(description: String) -> Shape {
        Shape {
            parts: Vec::new(),
            volume: 0.0,
            description,
        }
    }
    fn hull(&mut self, points: &[[f64; 3]]) {
        self.volume += hull_volume(points);
        let pts: Vec<Value> = points.iter().map(|p| pt(*p)).collect();
        self.parts.push(json!({"type": "hull", "points": pts}));
    }
    fn cuboid(&mut self, half: [f64; 3], position: [f64; 3]) {
        self.volume += 8.0 * half[0] * half[1] * half[2];
        self.parts
            .push(json!({"type": "box", "half_extents": pt(half), "position": pt(position)}));
    }
    fn cylinder(&mut self, radius: f64, half_height: f64, position: [f64; 3]) {
        self.volume += PI * radius * radius * 2.0 * half_height;
        self.parts
            .push(json!({"type": "cylinder", "radius": round6(radius),
            "half_height": round6(half_height), "position": pt(position)}));
    }
}

/// Vertices of the polygon `n . x <= d` (counter-clockwise), from lines `(angle of n, d)`; `None` if a line is
/// redundant or the polygon unbounded.
fn halfplane_polygon(lines: &[(f64, f64)]) -> Option<Vec<[f64; 2]>> {
    let m = lines.len();
    let mut verts = Vec::new();
    for i in 0..m {
        // the vertex between line i and line i+1 (facets in order of their normal angle)
        let (a1, d1) = lines[i];
        let (a2, d2) = lines[(i + 1) % m];
        let (n1, n2) = ((a1.cos(), a1.sin()), (a2.cos(), a2.sin()));
        let det = n1.0 * n2.1 - n1.1 * n2.0;
        if det <= 1e-6 {
            return None;
        }
        let x = (d1 * n2.1 - d2 * n1.1) / det;
        let y = (n1.0 * d2 - n2.0 * d1) / det;
        // inside every other line (else a facet vanishes)
        if lines
            .iter()
            .any(|(a, d)| a.cos() * x + a.sin() * y > d + 1e-9)
        {
            return None;
        }
        verts.push([x, y]);
    }
    Some(verts)
}

fn extents(points: &[[f64; 3]]) -> [f64; 3] {
    std::array::from_fn(|j| {
        let hi = points
            .iter()
            .map(|p| p[j])
            .fold(f64::NEG_INFINITY, f64::max);
        let lo = points.iter().map(|p| p[j]).fold(f64::INFINITY, f64::min);
        hi - lo
    })
}

fn in_size(e: &[f64]) -> bool {
    e.iter().all(|x| (SIZE_RANGE.0..=SIZE_RANGE.1).contains(x))
}

fn extrude(poly: &[[f64; 2]], h: f64) -> Vec<[f64; 3]> {
    poly.iter()
        .flat_map(|[x, y]| [[*x, *y, -h / 2.0], [*x, *y, h / 2.0]])
        .collect()
}

fn prism(n: &mut Noise) -> Shape {
    loop {
        let facets = 5 + (n.uniform() * 5.0) as usize;
        let h = uniform(n, SIZE_RANGE);
        let r = uniform(n, (0.03, 0.04));
        let mut incl = Vec::new();
        let lines: Vec<(f64, f64)> = (0..facets)
            .map(|i| {
                let at = TAU * (i as f64 + 0.3 * (n.uniform() - 0.5)) / facets as f64;
                let tilt = sign(n) * PRISM_MAX_INCLINATION * n.uniform();
                incl.push(tilt.to_degrees());
                // the facet passes through the point at distance r along `at`, normal turned by `tilt`
                let a = at + tilt;
                (a, r * tilt.cos())
            })
            .collect();
        let mut order: Vec<usize> = (0..facets).collect();
        order.sort_by(|a, b| lines[*a].0.total_cmp(&lines[*b].0));
        let sorted: Vec<(f64, f64)> = order.iter().map(|i| lines[*i]).collect();
        let Some(poly) = halfplane_polygon(&sorted) else {
            continue;
        };
        let pts = extrude(&poly, h);
        if !in_size(&extents(&pts)) {
            continue;
        }
        let list: Vec<String> = incl.iter().map(|d| format!("{d:.0}")).collect();
        let mut s = Shape::new(format!(
            "{facets}-facet prism, {:.0} mm high, facet inclinations {} deg",
            h * 1e3,
            list.join(", ")
        ));
        s.hull(&pts);
        return s;
    }
}

fn frustum(n: &mut Noise) -> Shape {
    let sides = 12 + (n.uniform() * 13.0) as usize;
    let h = uniform(n, SIZE_RANGE);
    let incl = uniform(n, (5.0, 20.0)).to_radians();
    let r_bottom = uniform(n, (0.03, 0.045));
    let r_top = r_bottom - h * incl.tan();
    let r_top = r_top.max(0.012);
    let mut pts = Vec::new();
    for i in 0..sides {
        let a = TAU * i as f64 / sides as f64;
        pts.push([r_bottom * a.cos(), r_bottom * a.sin(), -h / 2.0]);
        pts.push([r_top * a.cos(), r_top * a.sin(), h / 2.0]);
    }
    let mut s = Shape::new(format!(
        "{sides}-sided frustum, {:.0} mm high, radius {:.0} to {:.0} mm, sides {:.1} deg from vertical",
        h * 1e3,
        r_bottom * 1e3,
        r_top * 1e3,
        ((r_bottom - r_top) / h).atan().to_degrees()
    ));
    s.hull(&pts);
    s
}

fn cylinder(n: &mut Noise) -> Shape {
    let r = uniform(n, SIZE_RANGE) / 2.0;
    let h = uniform(n, SIZE_RANGE);
    let mut s = Shape::new(format!(
        "cylinder, radius {:.0} mm, {:.0} mm high",
        r * 1e3,
        h * 1e3
    ));
    s.cylinder(r, h / 2.0, [0.0; 3]);
    s
}

fn wedge(n: &mut Noise) -> Shape {
    loop {
        let h = uniform(n, SIZE_RANGE);
        let l = uniform(n, SIZE_RANGE);
        let base = uniform(n, SIZE_RANGE);
        let fi = uniform(n, (0.0, 25.0)).to_radians();
        let th = uniform(n, (0.0, 25.0)).to_radians();
        let top = base - h * (fi.tan() + th.tan());
        if top < 0.02 {
            continue;
        }
        let (xf, xt) = (base / 2.0, -base / 2.0);
        let cross = [
            [xf, -h / 2.0],
            [xf - h * fi.tan(), h / 2.0],
            [xt + h * th.tan(), h / 2.0],
            [xt, -h / 2.0],
        ];
        let pts: Vec<[f64; 3]> = cross
            .iter()
            .flat_map(|[x, z]| [[*x, -l / 2.0, *z], [*x, l / 2.0, *z]])
            .collect();
        let mut s = Shape::new(format!(
            "wedge (trapezoid prism), finger face {:.1} deg and thumb face {:.1} deg from vertical, {:.0} mm high, {:.0} mm base, {:.0} mm long",
            fi.to_degrees(),
            th.to_degrees(),
            h * 1e3,
            base * 1e3,
            l * 1e3
        ));
        s.hull(&pts);
        return s;
    }
}

fn grooved(n: &mut Noise) -> Shape {
    let h = uniform(n, SIZE_RANGE);
    let l = uniform(n, SIZE_RANGE);
    let width = uniform(n, SIZE_RANGE);
    let depth = uniform(n, (0.006, 0.012));
    let core = width / 2.0 - depth;
    let mut s = Shape::new(String::new());
    s.cuboid([core, l / 2.0, h / 2.0], [0.0; 3]);
    let mut what = Vec::new();
    for side in [1.0, -1.0] {
        // the groove's apex 30-50 % of the half height above or below the middle: the pre-grasp's contact at
        // mid-height lies on one wall, not in the apex
        let za = sign(n) * uniform(n, (0.3, 0.5)) * h / 2.0;
        what.push(format!("apex at {:+.0} mm", za * 1e3));
        for zend in [h / 2.0, -h / 2.0] {
            let pts: Vec<[f64; 3]> = [
                [side * core, za],
                [side * core, zend],
                [side * (core + depth), zend],
            ]
            .iter()
            .flat_map(|[x, z]| [[*x, -l / 2.0, *z], [*x, l / 2.0, *z]])
            .collect();
            s.hull(&pts);
        }
    }
    s.description = format!(
        "block with a V-groove {:.0} mm deep along the finger face ({}) and the thumb face ({}), {:.0} x {:.0} x {:.0} mm",
        depth * 1e3,
        what[0],
        what[1],
        width * 1e3,
        l * 1e3,
        h * 1e3
    );
    s
}

fn tilted_box(n: &mut Noise) -> Shape {
    loop {
        let h = uniform(n, SIZE_RANGE);
        let w = uniform(n, SIZE_RANGE);
        let d = uniform(n, SIZE_RANGE);
        let tilt = sign(n) * uniform(n, (10.0, 25.0)).to_radians();
        let yaw = uniform(n, (-20.0, 20.0)).to_radians();
        // the centroid over the base with a margin of a tenth of the width
        let shift = h * tilt.tan();
        if shift.abs() / 2.0 > 0.4 * w {
            continue;
        }
        let (c, sn) = (yaw.cos(), yaw.sin());
        let mut pts = Vec::new();
        for z in [-h / 2.0, h / 2.0] {
            let dx = (z + h / 2.0) * tilt.tan() - shift / 2.0;
            for x in [-w / 2.0, w / 2.0] {
                for y in [-d / 2.0, d / 2.0] {
                    let (x, y) = (x + dx, y);
                    pts.push([c * x - sn * y, sn * x + c * y, z]);
                }
            }
        }
        if !in_size(&extents(&pts)) {
            continue;
        }
        let mut s = Shape::new(format!(
            "box {:.0} x {:.0} x {:.0} mm turned {:.1} deg about y (cut flat at top and bottom), yaw {:.1} deg",
            w * 1e3,
            d * 1e3,
            h * 1e3,
            tilt.to_degrees(),
            yaw.to_degrees()
        ));
        s.hull(&pts);
        return s;
    }
}

fn compound(n: &mut Noise) -> Shape {
    let h = uniform(n, (0.05, 0.07));
    let cap = uniform(n, (0.01, SIZE_RANGE.1 - h));
    let depth = uniform(n, SIZE_RANGE);
    // the split between the two blocks along y, 10-20 mm off the middle (not in front of the middle finger)
    let split = sign(n) * uniform(n, (0.01, 0.02));
    let wa = uniform(n, SIZE_RANGE);
    let wb = uniform(n, SIZE_RANGE);
    let ya = (-depth / 2.0 + split) / 2.0;
    let yb = (depth / 2.0 + split) / 2.0;
    let mut s = Shape::new(format!(
        "two blocks {:.0} and {:.0} mm wide side by side ({:.0} mm deep in all, {:.0} mm high) with a cylinder {:.0} mm high on top",
        wa * 1e3,
        wb * 1e3,
        depth * 1e3,
        h * 1e3,
        cap * 1e3
    ));
    let top = h + cap;
    // object frame: z from -top/2 to top/2
    let zc = -top / 2.0 + h / 2.0;
    s.cuboid(
        [wa / 2.0, (split + depth / 2.0) / 2.0, h / 2.0],
        [0.0, ya, zc],
    );
    s.cuboid(
        [wb / 2.0, (depth / 2.0 - split) / 2.0, h / 2.0],
        [0.0, yb, zc],
    );
    let r = 0.4 * wa.min(wb).min(depth);
    s.cylinder(r, cap / 2.0, [0.0, 0.0, top / 2.0 - cap / 2.0]);
    s
}

/// Most shapes drawn for one object before [`generate_one`] gives up and returns the last (which
/// [`generate`] then reports as the reader's error).
pub const MAX_DRAWS: usize = 64;

/// The `i`-th object of `selection` for `seed`: the same (selection, seed, i) always gives the same file.
/// A shape the object reader refuses (e.g. found grasp points closer than 10 mm on a narrow wedge) is drawn
/// again from the object's stream, so an object valid at its first draw is unchanged by this.
pub fn generate_one(selection: Selection, seed: u64, i: usize) -> Generated {
    let family = selection.family(i);
    // one stream per object: objects do not depend on how many are generated
    let mut n = Noise::new(seed ^ (i as u64 + 1).wrapping_mul(0xD1B5_4A32_D192_ED03));
    let mu = uniform(&mut n, MU_RANGE);
    let density = uniform(&mut n, DENSITY_RANGE);
    let name = format!("{}-{:03}", family.as_str(), i);
    let file = format!("{name}.json");
    let mut draw = 0;
    loop {
        draw += 1;
        let shape = match family {
            Family::Prism => prism(&mut n),
            Family::Frustum => frustum(&mut n),
            Family::Cylinder => cylinder(&mut n),
            Family::Wedge => wedge(&mut n),
            Family::Grooved => grooved(&mut n),
            Family::TiltedBox => tilted_box(&mut n),
            Family::Compound => compound(&mut n),
        };
        let json = json!({
            "version": OBJECT_VERSION,
            "name": name,
            "description": format!("{} (generated: family {}, seed {seed}, index {i}, density {:.0} kg/m^3)",
                shape.description, family.as_str(), density),
            "material": MATERIAL,
            "mass": round6(density * shape.volume),
            "mu": (mu * 1e3).round() / 1e3,
            "parts": shape.parts,
            "placement": {"x": 0.0, "y": 0.0, "yaw": 0.0}
        });
        if draw >= MAX_DRAWS || ObjectSpec::from_json_str(&file, &json.to_string()).is_ok() {
            return Generated { file, family, json };
        }
    }
}

/// `count` objects of `selection` for `seed`, each validated by the object reader.
pub fn generate(
    selection: Selection,
    count: usize,
    seed: u64,
) -> Result<Vec<(Generated, ObjectSpec)>> {
    (0..count)
        .map(|i| {
            let g = generate_one(selection, seed, i);
            let o = ObjectSpec::from_json_str(&g.file, &g.json.to_string())?;
            Ok((g, o))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_family_is_valid_deterministic_and_in_its_ranges() {
        for f in FAMILIES {
            for seed in [1u64, 2] {
                let out = generate(Selection::One(f), 4, seed).unwrap();
                for (i, (g, o)) in out.iter().enumerate() {
                    assert_eq!(g.json, generate_one(Selection::One(f), seed, i).json);
                    assert!(g.json.get("grasp_points").is_none());
                    let (lo, hi) = super::super::object::bounds(&o.parts);
                    let e = hi - lo;
                    for j in 0..3 {
                        assert!(
                            e[j] >= SIZE_RANGE.0 - 1e-6 && e[j] <= SIZE_RANGE.1 + 1e-6,
                            "{}: extent {j} {} ({})",
                            g.file,
                            e[j],
                            o.description
                        );
                    }
                    assert!((MU_RANGE.0..=MU_RANGE.1).contains(&o.mu));
                    assert!(o.mass > 0.0 && o.mass < 0.4, "{}: {}", g.file, o.mass);
                }
            }
        }
        let a = generate_one(Selection::All, 5, 3);
        assert_eq!(a.family, FAMILIES[3]);
        assert_ne!(a.json, generate_one(Selection::All, 6, 3).json);
        assert!("cube".parse::<Selection>().is_err());
        // Seed 4242's wedge 24 is refused by the reader at its first draw (grasp points found closer than
        // 10 mm) and drawn again; every object of the 63 is valid.
        assert_eq!(generate(Selection::All, 63, 4242).unwrap().len(), 63);
        assert_eq!(
            "tilted-box".parse::<Selection>().unwrap(),
            Selection::One(Family::TiltedBox)
        );
    }
}
