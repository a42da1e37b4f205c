//! The 3D scene of a run as `visualization_msgs/msg/MarkerArray` (pure: state in, markers out): the
//! object's shape once on `/scene/object` (in the `object` frame, so it moves with `/tf`); at the display
//! rate on `/scene` the contact points and the measured and commanded fingertip forces as arrows (palm
//! frame); the true and estimated friction cones on `/scene/cones`, each in its own frame
//! ([`cone_frame`]) that `/tf` places at the contact every display tick, their geometry sent only when a
//! cone appears, disappears or changes its mu ([`cone_markers`]).
//!
//! A force arrow ends at its contact point (it pushes on the object); a friction cone opens outward from the
//! contact around the negated inward normal with half-angle `atan(mu)`: a force inside the cone is an arrow
//! inside the cone.

use super::channels::{quant, ANGLE_RESOLUTION, POSITION_RESOLUTION};
use super::frames;
use super::ros2::{ColorRgba, Header, Marker, MarkerArray, Point, RosPose, Vector3 as RosVector3};
use crate::sim::Part;
use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};

/// Marker types of `visualization_msgs/msg/Marker`.
mod kind {
    pub const ARROW: i32 = 0;
    pub const CUBE: i32 = 1;
    pub const CYLINDER: i32 = 3;
    pub const SPHERE_LIST: i32 = 7;
    pub const TRIANGLE_LIST: i32 = 11;
}

/// The `DELETE` action of `visualization_msgs/msg/Marker` (`ADD`, 0, is the default).
const DELETE: i32 = 2;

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

/// The pose of a cone with apex `at` opening along `-inward`: origin at the apex, z along the axis.
fn cone_pose(at: &Point3<f64>, inward: &Vector3<f64>) -> Isometry3<f64> {
    let axis = -inward.normalize();
    let rot = UnitQuaternion::rotation_between(&Vector3::z(), &axis).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    });
    Isometry3::from_parts(at.coords.into(), rot)
}

/// The triangles of a cone of half-angle `atan(mu)` in its own frame (apex at the origin, axis along z,
/// [`CONE_LENGTH`] long), at the logs' position resolution: they depend on `mu` only.
fn cone_points(mu: f64) -> Vec<Point> {
    let r = CONE_LENGTH * mu.max(0.0);
    let rim: Vec<Point3<f64>> = (0..=CONE_SEGMENTS)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / CONE_SEGMENTS as f64;
            Point3::new(r * a.cos(), r * a.sin(), CONE_LENGTH)
        })
        .collect();
    let apex = pt(&Point3::origin());
    (0..CONE_SEGMENTS)
        .flat_map(|k| [apex, pt(&rim[k]), pt(&rim[k + 1])])
        .collect()
}

/// A cone as a triangle list in `frame` with the pose `at` in it (the points in the cone's own frame).
fn cone(
    t: f64,
    frame: &str,
    ns: &str,
    id: i32,
    at: &Isometry3<f64>,
    mu: f64,
    color: ColorRgba,
) -> Marker {
    let mut m = marker(t, frame, ns, id, kind::TRIANGLE_LIST, color);
    m.pose = pose(at);
    m.points = cone_points(mu);
    m
}

/// The markers of one display tick on `/scene`: the contact points and the force arrows.
pub fn tick_markers(s: &SceneTick) -> MarkerArray {
    let t = s.t;
    let mut markers = Vec::with_capacity(1 + s.measured.len() + s.commanded.len());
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
    MarkerArray { markers }
}

/// The namespaces of the two cone sets, in the order of [`cones`].
pub const CONE_SETS: [&str; 2] = ["cone_true", "cone_estimated"];

fn cone_color(set: usize) -> ColorRgba {
    if set == 0 {
        rgba(0.2, 0.8, 0.2, 0.3)
    } else {
        rgba(0.9, 0.7, 0.1, 0.3)
    }
}

/// One friction cone of a display tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConeAt {
    /// The set: 0 true ([`CONE_SETS`]`[0]`), 1 estimated.
    pub set: usize,
    /// The finger (the marker's id).
    pub finger: usize,
    /// The cone's pose in the palm frame: origin at the contact (the apex), z along the outward normal.
    pub pose: Isometry3<f64>,
    /// Its mu (half-angle `atan(mu)`).
    pub mu: f64,
}

/// The cones of a tick: the true ones, then the estimated ones, each at its finger's contact point.
pub fn cones(s: &SceneTick) -> Vec<ConeAt> {
    let mut out = Vec::new();
    for (set, cs) in [&s.true_cones, &s.estimated_cones].into_iter().enumerate() {
        for (finger, (p, c)) in s.contacts.iter().zip(cs.iter()).enumerate() {
            if let Some((n, mu)) = c {
                out.push(ConeAt {
                    set,
                    finger,
                    pose: cone_pose(p, n),
                    mu: *mu,
                });
            }
        }
    }
    out
}

/// The frame of a cone: `<namespace>_<finger name>` (`cone_true_index`), placed by `/tf` in the palm frame.
pub fn cone_frame(set: usize, finger: &str) -> String {
    format!("{}_{finger}", CONE_SETS[set.min(1)])
}

/// `/scene/cones` when the cones change: every cone of `now` as a triangle list in its own frame (identity
/// pose, `frame_locked`, so it follows the frame `/tf` moves; `frame(set, finger)` names it), and a `DELETE`
/// for each cone of `before` (set, finger) that `now` no longer has. Each message holds every cone there is,
/// so the last one before any time draws the cones of that time.
pub fn cone_markers(
    t: f64,
    now: &[ConeAt],
    before: &[(usize, usize)],
    frame: impl Fn(usize, usize) -> String,
) -> MarkerArray {
    let mut markers: Vec<Marker> = now
        .iter()
        .map(|c| {
            cone(
                t,
                &frame(c.set, c.finger),
                CONE_SETS[c.set.min(1)],
                c.finger as i32,
                &Isometry3::identity(),
                c.mu,
                cone_color(c.set),
            )
        })
        .collect();
    for &(set, finger) in before {
        if !now.iter().any(|c| (c.set, c.finger) == (set, finger)) {
            let mut m = marker(
                t,
                &frame(set, finger),
                CONE_SETS[set.min(1)],
                finger as i32,
                kind::TRIANGLE_LIST,
                cone_color(set),
            );
            m.action = DELETE;
            markers.push(m);
        }
    }
    MarkerArray { markers }
}

/// The cones of a tick placed by their markers' poses in the palm frame (for a log without `/tf`): sent
/// every display tick.
pub fn placed_cone_markers(t: f64, now: &[ConeAt]) -> MarkerArray {
    MarkerArray {
        markers: now
            .iter()
            .map(|c| {
                let mut m = cone(
                    t,
                    frames::PALM,
                    CONE_SETS[c.set.min(1)],
                    c.finger as i32,
                    &c.pose,
                    c.mu,
                    cone_color(c.set),
                );
                m.frame_locked = false;
                m
            })
            .collect(),
    }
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
        assert_eq!(ns, ["contacts", "force_measured"]);
        // the arrow starts outside the object (z > 0 here), on the cone's axis; the cone opens up to z = L
        let a = &m.markers[1].points;
        assert!((a[0].z - 0.02).abs() < 1e-12 && a[1].z == 0.0);
        let cs = cones(&s);
        assert_eq!(cs.len(), 1);
        let placed = placed_cone_markers(s.t, &cs);
        let c = &placed.markers[0].points;
        assert_eq!(c.len(), 3 * CONE_SEGMENTS);
        let r = (c[1].x.powi(2) + c[1].y.powi(2)).sqrt();
        assert!((r - CONE_LENGTH * 0.5).abs() < 2e-6 && (c[1].z - CONE_LENGTH).abs() < 1e-12);
        // the cone's frame has z along the outward normal (+z here): the arrow lies inside the cone
        let tail = cs[0].pose.inverse() * Point3::new(a[0].x, a[0].y, a[0].z);
        assert!(tail.z > 0.0 && (tail.x.powi(2) + tail.y.powi(2)).sqrt() <= 0.5 * tail.z);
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

    fn tick(at: Point3<f64>, inward: Vector3<f64>, mu: f64) -> SceneTick {
        SceneTick {
            t: 0.5,
            contacts: vec![at, at],
            touch: vec![true, true],
            measured: vec![Vector3::zeros(); 2],
            commanded: vec![],
            true_cones: vec![Some((inward, mu)), None],
            estimated_cones: vec![None, Some((inward, 0.4))],
        }
    }

    #[test]
    fn a_cone_is_its_fixed_points_placed_by_its_frame_at_the_contact() {
        let at = Point3::new(0.03, -0.01, 0.08);
        let inward = Vector3::new(0.3, -0.5, 0.8).normalize();
        let mu = 0.6;
        let s = tick(at, inward, mu);
        let cs = cones(&s);
        assert_eq!(
            cs.iter().map(|c| (c.set, c.finger)).collect::<Vec<_>>(),
            [(0, 0), (1, 1)]
        );
        let frame = |set: usize, finger: usize| cone_frame(set, ["index", "thumb"][finger]);
        let geometry = cone_markers(s.t, &cs, &[], frame);
        let c = &geometry.markers[0];
        assert_eq!(c.ns.0, "cone_true");
        assert_eq!(c.header.frame_id.0, "cone_true_index");
        assert_eq!(
            geometry.markers[1].header.frame_id.0,
            "cone_estimated_thumb"
        );
        assert!(c.frame_locked && c.action == 0);
        assert_eq!(iso_of(&c.pose), Isometry3::identity());
        // the frame's pose (what /tf carries) puts the apex at the contact, each rim point CONE_LENGTH out
        // along -inward and CONE_LENGTH * mu off the axis (the half-angle atan(mu))
        let x = cs[0].pose;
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
        // the same drawing as the cone placed by its marker's pose in the palm frame
        let placed = placed_cone_markers(s.t, &cs);
        let p = &placed.markers[0];
        assert_eq!(p.header.frame_id.0, frames::PALM);
        assert!(p.points == c.points);
        let xp = iso_of(&p.pose);
        assert!((xp.translation.vector - x.translation.vector).norm() < 1e-6);
        assert!(xp.rotation.angle_to(&x.rotation) < 1e-5);
        // a cone with another normal: the same points, another frame pose
        let other = cones(&tick(at, Vector3::z(), mu));
        assert!(cone_markers(s.t, &other, &[], frame).markers[0].points == c.points);
        assert!(other[0].pose.rotation.angle_to(&x.rotation) > 0.1);
    }

    #[test]
    fn a_cone_that_disappears_is_deleted() {
        let at = Point3::new(0.0, 0.0, 0.1);
        let mut s = tick(at, -Vector3::z(), 0.5);
        s.estimated_cones = vec![None, None];
        let frame = |set: usize, finger: usize| cone_frame(set, &finger.to_string());
        let m = cone_markers(s.t, &cones(&s), &[(0, 0), (1, 1)], frame);
        let got: Vec<(&str, i32, i32, &str)> = m
            .markers
            .iter()
            .map(|m| {
                (
                    m.ns.0.as_str(),
                    m.id,
                    m.action,
                    m.header.frame_id.0.as_str(),
                )
            })
            .collect();
        assert_eq!(
            got,
            [
                ("cone_true", 0, 0, "cone_true_0"),
                ("cone_estimated", 1, DELETE, "cone_estimated_1")
            ]
        );
        assert!(m.markers[1].points.is_empty());
    }
}
