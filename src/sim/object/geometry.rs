//! Geometry of an object's convex parts: signed distance, support, bounds, ray casts, hull face planes.

use super::{Part, EXACT_HULL_POINTS};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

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
    pub(super) fn min_z(&self, pose: &Isometry3<f64>) -> f64 {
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

/// Signed distance to the union of the parts and the nearest face's outward normal.
pub(super) fn union_distance(parts: &[Part], p: &Point3<f64>) -> (f64, Vector3<f64>) {
    // Union of parts: the smallest signed distance. A point on one part's face but inside another part is
    // inside the union (negative), as it should be.
    parts.iter().map(|part| part.signed_distance(p)).fold(
        (f64::INFINITY, Vector3::zeros()),
        |a, b| if b.0 < a.0 { b } else { a },
    )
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
pub(super) fn hull_planes(pts: &[Point3<f64>]) -> Option<Vec<(Vector3<f64>, f64)>> {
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
