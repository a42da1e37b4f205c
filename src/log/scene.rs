//! The 3D scene of a run as `visualization_msgs/msg/MarkerArray` (pure: state in, markers out): the
//! object's shape once on `/scene/object` (in the `object` frame, so it moves with `/tf`), and at the
//! display rate on `/scene` the contact points, the measured and commanded fingertip forces as arrows, and
//! the true and estimated friction cones (palm frame).
//!
//! A force arrow ends at its contact point (it pushes on the object); a friction cone opens outward from the
//! contact around the negated inward normal with half-angle `atan(mu)`: a force inside the cone is an arrow
//! inside the cone.

use super::channels::{quant, ANGLE_RESOLUTION, POSITION_RESOLUTION};
use super::frames;
use super::ros2::{ColorRgba, Header, Marker, MarkerArray, Point, RosPose, Vector3 as RosVector3};
use crate::sim::Part;
use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};

/// Marker types and actions of `visualization_msgs/msg/Marker`.
mod kind {
    pub const ARROW: i32 = 0;
    pub const CUBE: i32 = 1;
    pub const CYLINDER: i32 = 3;
    pub const SPHERE_LIST: i32 = 7;
    pub const TRIANGLE_LIST: i32 = 11;
}

/// Arrow length per newton (m/N).
pub const FORCE_SCALE: f64 = 0.01;
/// Length of a drawn friction cone (m).
pub const CONE_LENGTH: f64 = 0.02;
/// Segments of a drawn cone.
const CONE_SEGMENTS: usize = 16;

fn rgba(r: f32, g: f32, b: f32, a: f32) -> ColorRgba {
    ColorRgba { r, g, b, a }
}

/// A point at the logs' position resolution.
fn pt(p: &Point3<f64>) -> Point {
    Point {
        x: quant(p.x, POSITION_RESOLUTION),
        y: quant(p.y, POSITION_RESOLUTION),
        z: quant(p.z, POSITION_RESOLUTION),
    }
}

/// A pose at the logs' position and quaternion resolution.
fn pose(iso: &Isometry3<f64>) -> RosPose {
    let p = iso.translation.vector;
    let q = iso.rotation.quaternion();
    let a = |x: f64| quant(x, ANGLE_RESOLUTION);
    RosPose::new(
        &[
            quant(p.x, POSITION_RESOLUTION),
            quant(p.y, POSITION_RESOLUTION),
            quant(p.z, POSITION_RESOLUTION),
        ],
        &[a(q.i), a(q.j), a(q.k), a(q.w)],
    )
}

fn marker(t: f64, frame: &str, ns: &str, id: i32, kind: i32, color: ColorRgba) -> Marker {
    Marker {
        header: Header::new(t, frame),
        ns: ns.into(),
        id,
        kind,
        action: 0,
        pose: pose(&Isometry3::identity()),
        scale: RosVector3 {
            x: 1.0,
            y: 1.0,
            z: 1.0,
        },
        color,
        frame_locked: true,
        ..Default::default()
    }
}

/// The triangles of a convex hull given by its points and outward face planes `(n, d)`: each face's points
/// ordered around their centroid and fanned.
pub fn hull_triangles(
    points: &[Point3<f64>],
    planes: &[(Vector3<f64>, f64)],
) -> Vec<[Point3<f64>; 3]> {
    let size = points
        .iter()
        .map(|p| p.coords.norm())
        .fold(0.0f64, f64::max)
        .max(1e-3);
    let mut tris = Vec::new();
    for (n, d) in planes {
        let face: Vec<&Point3<f64>> = points
            .iter()
            .filter(|p| (n.dot(&p.coords) - d).abs() <= 1e-6 * size)
            .collect();
        if face.len() < 3 {
            continue;
        }
        let c = face.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / face.len() as f64;
        let u = (face[0].coords - c).normalize();
        let v = n.normalize().cross(&u);
        let mut ordered: Vec<(f64, &Point3<f64>)> = face
            .iter()
            .map(|p| {
                let r = p.coords - c;
                (r.dot(&v).atan2(r.dot(&u)), *p)
            })
            .collect();
        ordered.sort_by(|a, b| a.0.total_cmp(&b.0));
        for k in 1..ordered.len() - 1 {
            tris.push([*ordered[0].1, *ordered[k].1, *ordered[k + 1].1]);
        }
    }
    tris
}

/// The object's parts as markers in the `object` frame (boxes, cylinders, hulls as triangle lists).
pub fn object_markers(t: f64, parts: &[Part]) -> MarkerArray {
    let color = rgba(0.8, 0.6, 0.3, 0.7);
    let markers = parts
        .iter()
        .enumerate()
        .map(|(i, part)| {
            let mut m = marker(t, frames::OBJECT, "object", i as i32, kind::CUBE, color);
            match part {
                Part::Box {
                    half_extents,
                    pose: p,
                } => {
                    m.pose = pose(p);
                    m.scale = RosVector3 {
                        x: 2.0 * half_extents.x,
                        y: 2.0 * half_extents.y,
                        z: 2.0 * half_extents.z,
                    };
                }
                Part::Cylinder {
                    radius,
                    half_height,
                    pose: p,
                } => {
                    m.kind = kind::CYLINDER;
                    m.pose = pose(p);
                    m.scale = RosVector3 {
                        x: 2.0 * radius,
                        y: 2.0 * radius,
                        z: 2.0 * half_height,
                    };
                }
                Part::Hull { points, planes } => {
                    m.kind = kind::TRIANGLE_LIST;
                    m.points = hull_triangles(points, planes)
                        .iter()
                        .flat_map(|t| t.iter().map(pt).collect::<Vec<_>>())
                        .collect();
                }
            }
            m
        })
        .collect();
    MarkerArray { markers }
}

/// Friction cones per finger: the inward unit normal (where known) and mu.
pub type Cones = Vec<Option<(Vector3<f64>, f64)>>;

/// What the scene of one display tick shows (palm frame).
#[derive(Debug, Clone, Default)]
pub struct SceneTick {
    /// Time (s).
    pub t: f64,
    /// Contact points (m).
    pub contacts: Vec<Point3<f64>>,
    /// Touch flags.
    pub touch: Vec<bool>,
    /// Measured fingertip forces on the object (N).
    pub measured: Vec<Vector3<f64>>,
    /// Commanded fingertip forces (N), where there are any.
    pub commanded: Vec<Vector3<f64>>,
    /// The true cones: inward unit normal (where the finger is in contact) and the true mu.
    pub true_cones: Vec<Option<(Vector3<f64>, f64)>>,
    /// The estimated cones of the contact model: inward unit normal and mu.
    pub estimated_cones: Vec<Option<(Vector3<f64>, f64)>>,
}

fn arrow(
    t: f64,
    ns: &str,
    id: i32,
    at: &Point3<f64>,
    f: &Vector3<f64>,
    color: ColorRgba,
) -> Marker {
    let mut m = marker(t, frames::PALM, ns, id, kind::ARROW, color);
    m.frame_locked = false;
    m.points = vec![pt(&(at - f * FORCE_SCALE)), pt(at)];
    m.scale = RosVector3 {
        x: 0.002,
        y: 0.004,
        z: 0.004,
    };
    m
}

/// A cone with apex `at` opening along `-inward` with half-angle `atan(mu)`, as a triangle list in the cone's
/// own frame (the marker's pose: origin at the apex, z along the axis). Its points depend on `mu` only, so
/// the cones of successive ticks repeat the same bytes and only the pose changes.
fn cone(
    t: f64,
    ns: &str,
    id: i32,
    at: &Point3<f64>,
    inward: &Vector3<f64>,
    mu: f64,
    color: ColorRgba,
) -> Marker {
    let mut m = marker(t, frames::PALM, ns, id, kind::TRIANGLE_LIST, color);
    m.frame_locked = false;
    let axis = -inward.normalize();
    let rot = UnitQuaternion::rotation_between(&Vector3::z(), &axis).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    });
    m.pose = pose(&Isometry3::from_parts(at.coords.into(), rot));
    let r = CONE_LENGTH * mu.max(0.0);
    let rim: Vec<Point3<f64>> = (0..=CONE_SEGMENTS)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / CONE_SEGMENTS as f64;
            Point3::new(r * a.cos(), r * a.sin(), CONE_LENGTH)
        })
        .collect();
    let apex = Point3::origin();
    for k in 0..CONE_SEGMENTS {
        m.points.extend([pt(&apex), pt(&rim[k]), pt(&rim[k + 1])]);
    }
    m
}

/// The markers of one display tick.
pub fn tick_markers(s: &SceneTick) -> MarkerArray {
    let t = s.t;
    let mut markers = Vec::new();
    let mut contacts = marker(
        t,
        frames::PALM,
        "contacts",
        0,
        kind::SPHERE_LIST,
        rgba(0.1, 0.8, 0.2, 1.0),
    );
    contacts.frame_locked = false;
    contacts.scale = RosVector3 {
        x: 0.006,
        y: 0.006,
        z: 0.006,
    };
    contacts.points = s.contacts.iter().map(pt).collect();
    contacts.colors = s
        .touch
        .iter()
        .map(|&b| {
            if b {
                rgba(0.1, 0.8, 0.2, 1.0)
            } else {
                rgba(0.5, 0.5, 0.5, 1.0)
            }
        })
        .collect();
    markers.push(contacts);
    for (k, (p, f)) in s.contacts.iter().zip(&s.measured).enumerate() {
        markers.push(arrow(
            t,
            "force_measured",
            k as i32,
            p,
            f,
            rgba(0.9, 0.1, 0.1, 1.0),
        ));
    }
    for (k, (p, f)) in s.contacts.iter().zip(&s.commanded).enumerate() {
        markers.push(arrow(
            t,
            "force_commanded",
            k as i32,
            p,
            f,
            rgba(0.1, 0.3, 0.9, 1.0),
        ));
    }
    for (ns, cones, color) in [
        ("cone_true", &s.true_cones, rgba(0.2, 0.8, 0.2, 0.3)),
        (
            "cone_estimated",
            &s.estimated_cones,
            rgba(0.9, 0.7, 0.1, 0.3),
        ),
    ] {
        for (k, (p, c)) in s.contacts.iter().zip(cones.iter()).enumerate() {
            if let Some((n, mu)) = c {
                markers.push(cone(t, ns, k as i32, p, n, *mu, color));
            }
        }
    }
    MarkerArray { markers }
}

/// The true friction cones of a hand that knows them: per finger the inward normal (where in contact) and
/// the true mu.
pub fn true_cones<H: crate::hand::HandSensors + ?Sized>(
    hand: &H,
) -> Vec<Option<(nalgebra::Vector3<f64>, f64)>> {
    match (hand.true_contact_normals(), hand.true_mu()) {
        (Some(ns), Some(mu)) => ns.iter().map(|n| n.map(|n| (-n, mu))).collect(),
        _ => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cube_hull_has_twelve_outward_triangles() {
        let mut points = Vec::new();
        for x in [-1.0, 1.0] {
            for y in [-1.0, 1.0] {
                for z in [-1.0, 1.0] {
                    points.push(Point3::new(x, y, z) * 0.01);
                }
            }
        }
        let planes: Vec<(Vector3<f64>, f64)> = [
            Vector3::x(),
            -Vector3::x(),
            Vector3::y(),
            -Vector3::y(),
            Vector3::z(),
            -Vector3::z(),
        ]
        .iter()
        .map(|n| (*n, 0.01))
        .collect();
        let tris = hull_triangles(&points, &planes);
        assert_eq!(tris.len(), 12);
        let area: f64 = tris
            .iter()
            .map(|[a, b, c]| (b - a).cross(&(c - a)).norm() / 2.0)
            .sum();
        assert!((area - 6.0 * 4e-4).abs() < 1e-12, "{area}");
        // counter-clockwise seen from outside: each triangle's normal points away from the centre
        assert!(tris
            .iter()
            .all(|[a, b, c]| (b - a).cross(&(c - a)).dot(&a.coords) > 0.0));
    }

    #[test]
    fn a_force_inside_the_cone_is_an_arrow_inside_it() {
        let s = SceneTick {
            t: 1.0,
            contacts: vec![Point3::origin()],
            touch: vec![true],
            measured: vec![Vector3::new(0.0, 0.0, -2.0)],
            commanded: vec![],
            true_cones: vec![Some((Vector3::new(0.0, 0.0, -1.0), 0.5))],
            estimated_cones: vec![None],
        };
        let m = tick_markers(&s);
        let ns: Vec<&str> = m.markers.iter().map(|m| m.ns.0.as_str()).collect();
        assert_eq!(ns, ["contacts", "force_measured", "cone_true"]);
        // the arrow starts outside the object (z > 0 here), on the cone's axis; the cone opens up to z = L
        let a = &m.markers[1].points;
        assert!((a[0].z - 0.02).abs() < 1e-12 && a[1].z == 0.0);
        let c = &m.markers[2].points;
        assert_eq!(c.len(), 3 * CONE_SEGMENTS);
        let r = (c[1].x.powi(2) + c[1].y.powi(2)).sqrt();
        assert!((r - CONE_LENGTH * 0.5).abs() < 2e-6 && (c[1].z - CONE_LENGTH).abs() < 1e-12);
    }

    fn iso_of(p: &RosPose) -> Isometry3<f64> {
        let q = nalgebra::Quaternion::new(
            p.orientation.w,
            p.orientation.x,
            p.orientation.y,
            p.orientation.z,
        );
        Isometry3::from_parts(
            Vector3::new(p.position.x, p.position.y, p.position.z).into(),
            UnitQuaternion::from_quaternion(q),
        )
    }

    #[test]
    fn a_cone_is_its_fixed_points_placed_by_its_pose_at_the_contact() {
        let at = Point3::new(0.03, -0.01, 0.08);
        let inward = Vector3::new(0.3, -0.5, 0.8).normalize();
        let mu = 0.6;
        let cones = |inward: Vector3<f64>| SceneTick {
            t: 0.5,
            contacts: vec![at],
            touch: vec![true],
            measured: vec![Vector3::zeros()],
            commanded: vec![],
            true_cones: vec![Some((inward, mu))],
            estimated_cones: vec![None],
        };
        let m = tick_markers(&cones(inward));
        let c = m.markers.iter().find(|m| m.ns.0 == "cone_true").unwrap();
        let x = iso_of(&c.pose);
        // in the palm frame: the apex at the contact, each rim point CONE_LENGTH out along -inward and
        // CONE_LENGTH * mu off the axis (the half-angle atan(mu))
        for (k, p) in c.points.iter().enumerate() {
            let w = x * Point3::new(p.x, p.y, p.z);
            let d = w - at;
            let along = d.dot(&-inward);
            let off = (d - (-inward) * along).norm();
            if k % 3 == 0 {
                assert!(d.norm() < 2e-6, "{k}: {d:?}");
            } else {
                assert!((along - CONE_LENGTH).abs() < 2e-6, "{k}: {along}");
                assert!((off - CONE_LENGTH * mu).abs() < 2e-6, "{k}: {off}");
            }
        }
        // the points of a cone with another normal are the same bytes: only the pose differs
        let other = tick_markers(&cones(Vector3::new(0.0, 0.0, 1.0)));
        let o = other
            .markers
            .iter()
            .find(|m| m.ns.0 == "cone_true")
            .unwrap();
        assert!(o.points == c.points);
        assert!(
            o.pose.orientation.z != c.pose.orientation.z
                || o.pose.orientation.x != c.pose.orientation.x
        );
    }
}
