//! Exploration on the simulated hand (rapier): obj1 with the motion guard, and the ignored campaign and
//! false-slip diagnostics (`cargo test --release --test it -- --ignored --nocapture explore_sim::`).

use hx::explore::*;
use hx::log::msg::EventKind;
use hx::sim::{explore_simulated, SimExploreOptions};

fn params(mode: SearchMode) -> ExploreParams {
    let mut p = ExploreParams::default();
    p.stage2.mode = mode;
    p
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let k = v.len();
    if k % 2 == 1 {
        v[k / 2]
    } else {
        (v[k / 2 - 1] + v[k / 2]) / 2.0
    }
}

fn sim_opts(object: &str, seed: u64, mode: SearchMode) -> SimExploreOptions {
    SimExploreOptions {
        object: object.into(),
        fidelity: hx::sim::Fidelity::Fingertips,
        tip_contact: hx::sim::TipContactModel::Point,
        tip_position: hx::sim::TipPosition::ContactPoint,
        seed,
        params: params(mode),
        log: None,
        command_line: "test".into(),
    }
}

/// obj1 seed 8 on the simulator: before the motion guard the residual wrench of eq. 6 (no exact balance
/// with a searched finger's trial direction) pushed the object off in the first stage-2 trial (a safety
/// stop: at 10 mm, or since the fourth session's narrow-phase settings a finger losing touch at 2.0 s as the
/// object slides); now the guard ends that trial and the exploration finishes with the object within 5 mm.
#[test]
fn simulated_hand_explores_obj1_and_the_guard_keeps_the_object() {
    let mut lines = vec![];
    let mut trace = None;
    for limit in [Some(1.5e-3), None] {
        let mut o = sim_opts("obj1", 8, SearchMode::Parallel);
        o.params.stage2.motion_limit = limit;
        let out = explore_simulated(&o, &mut |p| lines.push(p.message.clone())).unwrap();
        if limit.is_none() {
            // a safety stop: the object pushed off (10 mm) or, as the object slides, a finger losing touch
            let e = out.model.unwrap_err().to_string();
            assert!(
                e.contains("object moved") || e.contains("lost touch"),
                "{e}"
            );
            break;
        }
        let m = out
            .model
            .unwrap_or_else(|e| panic!("{e}\n{}", lines.join("\n")));
        eprintln!("{}", m.summary());
        assert!(m.ground_truth.is_some());
        assert!(m.object_displacement.max_m < 5e-3);
        assert!(out
            .trace
            .events
            .iter()
            .any(|e| e.kind == EventKind::TrialEnd && e.data["reason"] == "object_moved"));
        let back = estimate(&out.trace, &params(SearchMode::Parallel).judge(), "t").unwrap();
        assert_eq!(back, m);
        trace = Some(out.trace);
    }
    assert!(trace.is_some());
}

/// The bar on the simulator: obj1-3 x 10 seeds (run with `--ignored --nocapture`).
#[test]
#[ignore]
fn simulated_campaign() {
    let objects = std::env::var("HX_OBJECTS").unwrap_or_else(|_| "obj1,obj2,obj3".into());
    for object in objects.split(',') {
        for mode in [SearchMode::Parallel, SearchMode::Sequential] {
            let mut ne = vec![];
            let mut me = vec![];
            let mut disp: f64 = 0.0;
            let mut times = vec![];
            let mut failed = 0;
            for seed in 0..10 {
                let out = explore_simulated(&sim_opts(object, seed, mode), &mut |_| {}).unwrap();
                match out.model {
                    Ok(m) => {
                        let e = m.errors.clone().unwrap();
                        ne.extend(e.normal_deg.iter().copied());
                        me.extend(e.mu_abs);
                        disp = disp.max(m.object_displacement.max_m);
                        times.push(m.duration.total_s);
                    }
                    Err(e) => {
                        eprintln!("{object} seed {seed}: {e}");
                        failed += 1;
                    }
                }
            }
            eprintln!(
                "{object} {}: normal error median {:.2} deg max {:.2}; mu error median {:.3} max {:.3} ({} with mu); \
                 displacement max {:.2} mm; sim time median {:.2} s; {failed} stopped",
                mode.name(),
                if ne.is_empty() { f64::NAN } else { median(ne.clone()) },
                ne.iter().copied().fold(0.0, f64::max),
                if me.is_empty() { f64::NAN } else { median(me.clone()) },
                me.iter().copied().fold(0.0, f64::max),
                me.len(),
                disp * 1e3,
                if times.is_empty() { f64::NAN } else { median(times.clone()) },
            );
        }
    }
}

/// A simulated hand that records, each period, every contact's true position in the object frame and
/// the object's true rotation since the start: the diagnostic of false slips (run with `--ignored`).
struct Watched {
    hand: hx::sim::SimHand,
    /// (t, contact points in the object frame, object rotation angle since the start, rad)
    log: Vec<(f64, Vec<nalgebra::Point3<f64>>, f64)>,
    x0: nalgebra::Isometry3<f64>,
}

impl hx::hand::HandSensors for Watched {
    fn layout(&self) -> &hx::hand::HandLayout {
        self.hand.layout()
    }
    fn observe(&self) -> hx::hand::Observation {
        self.hand.observe()
    }
    fn advance(&mut self) -> hx::Result<bool> {
        let r = self.hand.advance()?;
        let x = self.hand.true_object_pose();
        let o = self.hand.observe();
        let pts = o.tips.iter().map(|p| x.inverse() * p).collect();
        self.log
            .push((o.t, pts, self.x0.rotation.angle_to(&x.rotation)));
        Ok(r)
    }
}
impl hx::hand::Hand for Watched {
    fn command(&mut self, c: &hx::hand::Command) -> hx::Result<()> {
        self.hand.command(c)
    }
}

#[test]
#[ignore]
fn diagnose_false_slips() {
    use hx::hand::HandSensors;
    let object = std::env::var("HX_OBJECT").unwrap_or_else(|_| "obj1".into());
    let seed: u64 = std::env::var("HX_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let spec = hx::sim::variation::vary(&hx::sim::ObjectSpec::load(&object).unwrap(), seed);
    let mut hand = hx::sim::SimHand::new(spec, hx::sim::Fidelity::Fingertips, seed).unwrap();
    hand.pregrasp().unwrap();
    let x0 = hand.true_object_pose();
    let mut w = Watched {
        hand,
        log: vec![],
        x0,
    };
    let o0 = w.observe();
    let p0: Vec<_> = o0.tips.iter().map(|p| x0.inverse() * p).collect();
    let mut trace = Trace::default();
    let flag = |k: &str| std::env::var(k).is_ok_and(|v| v == "1");
    let mut p = params(SearchMode::Parallel);
    if flag("HX_PROBE_THUMB") {
        p.probes.fingers = ProbeFingers::FingersAndThumb;
    }
    if flag("HX_ROUNDS") {
        p.stage1.mode = Stage1Mode::Rounds;
    }
    let t_from: f64 = std::env::var("HX_FROM")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.0);
    let t_to: f64 = std::env::var("HX_TO")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1e9);
    let r = explore_into(&mut w, &p, &object, &mut trace, &mut |p| {
        eprintln!("[{}] {}", p.stage, p.message)
    });
    if let Err(e) = &r {
        eprintln!("stopped: {e}");
    }
    for e in &trace.events {
        if e.kind != EventKind::RegraspStart {
            eprintln!(
                "{:.3} {} {:?} {:?} {}",
                e.t, e.stage, e.kind, e.finger, e.data
            );
        }
    }
    // every 10th period: true slip (object frame) per finger (mm) and object rotation (deg)
    let thumb = w.layout().thumb;
    for (k, (t, pts, rot)) in w.log.iter().enumerate() {
        if k % 5 != 0 || *t < t_from || *t > t_to {
            continue;
        }
        let s: Vec<String> = pts
            .iter()
            .zip(&p0)
            .map(|(p, q)| format!("{:5.2}", (p - q).norm() * 1e3))
            .collect();
        let tr = trace.tips.iter().find(|x| x.t >= *t);
        let rel: Vec<String> = match tr {
            Some(x) => (0..pts.len())
                .map(|i| {
                    let v = |a: &[f64; 3]| nalgebra::Vector3::new(a[0], a[1], a[2]);
                    let d = (v(&x.position[i]) - v(&x.position[thumb]))
                        - (v(&trace.tips[0].position[i]) - v(&trace.tips[0].position[thumb]));
                    format!("{:5.2}", d.norm() * 1e3)
                })
                .collect(),
            None => vec![],
        };
        eprintln!(
            "t {t:.3} true slip mm [{}] thumb-rel mm [{}] rot {:.2} deg",
            s.join(" "),
            rel.join(" "),
            rot.to_degrees()
        );
    }
}

/// `hx explore --params data/explore-hx.json` is the default exploration byte for byte (contact model and
/// printed lines), and `--params data/explore-paper.json` is `--preset paper`'s (obj1, seed 1). On the
/// fingertips hand: what is compared is how the parameters are read, which the hand does not change, and its
/// explorations run the same stages (stage 1, probes, stage 2) at a quarter of the articulated hand's cost;
/// the paper's procedure still gives another model there.
#[test]
fn params_file_of_a_preset_explores_as_the_preset() {
    let dir = tempfile::tempdir().unwrap();
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data");
    let explore = |name: &str, extra: &[&str]| {
        let out = dir.path().join(format!("{name}.json"));
        let mut c = assert_cmd::Command::cargo_bin("hx").unwrap();
        c.args(["explore", "--object", "obj1", "--seed", "1"])
            .args(["--fidelity", "fingertips", "-o"])
            .arg(&out)
            .args(extra);
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let stdout = String::from_utf8_lossy(&o.stdout).replace(&*out.to_string_lossy(), "OUT");
        (std::fs::read(&out).unwrap(), stdout)
    };
    let hx_file = data.join("explore-hx.json");
    let paper_file = data.join("explore-paper.json");
    let default = explore("default", &[]);
    assert_eq!(
        explore("hx-file", &["--params", hx_file.to_str().unwrap()]),
        default
    );
    let paper = explore("paper", &["--preset", "paper"]);
    assert_ne!(
        paper.0, default.0,
        "the paper's procedure gives another model"
    );
    assert_eq!(
        explore("paper-file", &["--params", paper_file.to_str().unwrap()]),
        paper
    );
}

/// Writes the generated object `index` of `selection` and generator seed `seed` to `dir` (its file name
/// checked against `file`) and returns its path.
fn generated(
    dir: &std::path::Path,
    selection: hx::sim::family::Selection,
    seed: u64,
    index: usize,
    file: &str,
) -> String {
    let g = hx::sim::family::generate_one(selection, seed, index);
    assert_eq!(g.file, file);
    let path = dir.join(&g.file);
    std::fs::write(&path, g.json.to_string()).unwrap();
    path.to_str().unwrap().into()
}

/// Explores `object` on the articulated hand with hx's defaults and noise seed `seed`: the model (the run
/// must finish), the trace and the progress lines.
fn explore_by_default(object: &str, seed: u64) -> (ContactModel, Trace, Vec<String>) {
    let o = SimExploreOptions {
        object: object.into(),
        fidelity: hx::sim::Fidelity::Articulated,
        tip_contact: hx::sim::TipContactModel::Point,
        tip_position: hx::sim::TipPosition::ContactPoint,
        seed,
        params: ExploreParams::default(),
        log: None,
        command_line: "test".into(),
    };
    let mut lines = vec![];
    let out = explore_simulated(&o, &mut |p| lines.push(p.message.clone())).unwrap();
    let m = out
        .model
        .unwrap_or_else(|e| panic!("{e}\n{}", lines.join("\n")));
    (m, out.trace, lines)
}

/// Asserts that every finger touches right after the pre-grasp of `object` (articulated hand, noise seed 0).
fn assert_pregrasp_touches(object: &str) {
    use hx::hand::HandSensors;
    let scene = hx::sim::Scene::grasped(&hx::sim::SceneOptions::trial(
        object,
        hx::sim::Fidelity::Articulated,
        0,
    ))
    .unwrap();
    let o = scene.hand.observe();
    assert!(
        o.touch.iter().all(|&t| t),
        "touch after the pre-grasp: {:?}",
        o.touch
    );
}

/// A generated 9-facet prism (family suite seed 101, object 0; facets inclined up to 30 deg) on the
/// articulated hand: the pre-grasp's settling toward the centre of the tips leaves the ring out of touch
/// (the object shifts under the others), and the exploration could not start ("exploration needs every
/// finger in touch at the start; ring is not"). The pre-grasp closes such a finger again from where it is.
#[test]
fn a_finger_the_pregrasp_left_out_of_touch_closes_again() {
    let dir = tempfile::tempdir().unwrap();
    let selection = hx::sim::family::Selection::All;
    assert_pregrasp_touches(&generated(dir.path(), selection, 101, 0, "prism-000.json"));
}

/// A generated 15-sided frustum (frustum family, seed 103, object 2; sides 16 deg from vertical, mu 0.53) on
/// the articulated hand, noise seed 0: while the grasp settles the object shifts and a finger lifts off; held
/// at its touch point, it stayed off and the exploration could not start ("exploration needs every finger
/// in touch at the start; index is not"). A finger that loses touch while the grasp settles keeps closing
/// along its direction, and the exploration starts and finishes.
#[test]
fn a_finger_that_loses_touch_while_the_grasp_settles_keeps_closing() {
    let dir = tempfile::tempdir().unwrap();
    let frustum = hx::sim::family::Selection::One(hx::sim::family::Family::Frustum);
    let object = generated(dir.path(), frustum, 103, 2, "frustum-002.json");
    let (m, _, lines) = explore_by_default(&object, 0);
    assert!(
        lines
            .iter()
            .any(|l| l.contains("pre-grasp") && l.contains("done")),
        "{}",
        lines.join("\n")
    );
    assert_eq!(m.fingers.len(), 4);
}

/// A generated grooved block (suite seed 101, object 4; mu 0.27) on the articulated hand, noise seed 0: each
/// stage-2 trial moves it a few mm on the table and the thumb-relative regrasps kept the drift, so it reached
/// the 10 mm bound and the exploration stopped ("the object moved 11.3 mm"). With recentring
/// (`regrasp.recentre_beyond`, 5 mm) a regrasp that starts beyond 5 mm first moves the grasp back by the
/// object's drift and carries it back: the exploration finishes and no regrasp starts beyond the bound.
#[test]
fn recentring_regrasps_carry_a_drifting_object_back() {
    let dir = tempfile::tempdir().unwrap();
    let selection = hx::sim::family::Selection::All;
    let object = generated(dir.path(), selection, 101, 4, "grooved-004.json");
    let (m, trace, lines) = explore_by_default(&object, 0);
    let recentred: Vec<f64> = trace
        .events
        .iter()
        .filter(|e| e.kind == EventKind::RegraspStart)
        .filter_map(|e| e.data.get("recentre_m").and_then(|v| v.as_f64()))
        .collect();
    eprintln!("recentring regrasps at {recentred:?} m; mu {:?}", m.mu);
    assert!(!recentred.is_empty(), "{}", lines.join("\n"));
    assert!(recentred.iter().all(|&d| d > 5e-3 && d < 10e-3));
    assert!(m.object_displacement.max_m < 10e-3);
    // each recentring regrasp brings the object (marker) back to less than half its drift: the grasp moved
    // as it is carries it (goals at the initial contacts' absolute positions left it 5.4 -> 6.0 mm here)
    let drift_at = |t: f64| {
        let m0 = &trace.markers[0].position;
        let m = trace
            .markers
            .iter()
            .rev()
            .find(|p| p.t <= t + 1e-9)
            .unwrap_or(&trace.markers[0]);
        (0..3)
            .map(|k| (m.position[k] - m0[k]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    for (k, e) in trace.events.iter().enumerate() {
        if e.kind != EventKind::RegraspStart || e.data.get("recentre_m").is_none() {
            continue;
        }
        let end = trace.events[k + 1..]
            .iter()
            .find(|x| x.kind == EventKind::RegraspEnd && x.finger.is_none())
            .unwrap();
        let (before, after) = (drift_at(e.t), drift_at(end.t));
        assert!(
            after < 0.5 * before,
            "recentring at t = {:.3} s: {:.2} -> {:.2} mm",
            e.t,
            before * 1e3,
            after * 1e3
        );
    }
}

/// obj3 seed 2 on the articulated hand with hx's defaults (the thumb probed, normals from the sensed
/// force): the thumb's normal is estimated, and the exploration's trace re-estimates to the same model.
#[test]
fn obj3_explores_with_the_thumb_probed() {
    let (m, trace, _) = explore_by_default("obj3", 2);
    let e = m.errors.as_ref().unwrap();
    eprintln!("{}", m.summary());
    assert!(m.fingers[3].probe.is_some(), "the thumb is probed");
    assert!(
        e.normal_deg[3] < 5.0,
        "thumb normal error {:?}",
        e.normal_deg
    );
    assert!(median(e.normal_deg.clone()) < 3.0, "{:?}", e.normal_deg);
    assert_eq!(m.params.normal_rule, "sensed");
    let back = estimate(&trace, &ExploreParams::default().judge(), "t").unwrap();
    assert_eq!(back, m);
}

/// obj1 seed 9 on the articulated hand with hx's defaults: in stage 2 the middle finger loses touch, is
/// re-approached along its normal estimate and touches again, and the exploration goes on to a model whose
/// fingers' normals are within 5 deg.
#[test]
fn obj1_recovers_a_finger_that_loses_touch() {
    let (m, _, lines) = explore_by_default("obj1", 9);
    let e = m.errors.as_ref().unwrap();
    eprintln!("{}", m.summary());
    assert!(
        lines
            .iter()
            .any(|l| l.contains("lost touch") && l.contains("re-approached")),
        "{}",
        lines.join("\n")
    );
    assert!(
        e.normal_deg[..3].iter().all(|d| *d < 5.0),
        "{:?}",
        e.normal_deg
    );
}

/// A finger that slid off its face pressing along a normal estimate that is far off is re-approached along
/// its centre-bound direction when the normal does not bring touch back. The benchmark suite's prism-007
/// (seed 20261222, a 5-facet prism with facets inclined up to 17 deg, mu 0.26), exploration seed 2: the
/// ring's stage-1 "slip" is the object turning under the thumb, its eq. 2 normal 68 deg off, and pressing
/// along it lifts the ring off at once; re-approached along its normal it never touches (the exploration
/// stopped there), along its centre-bound direction it does, and the exploration finishes; the refuted
/// stage-1 slip is taken back and the ring is probed.
#[test]
fn a_finger_lifted_off_by_its_normal_estimate_is_recovered_along_its_centre_bound_direction() {
    let g = hx::sim::family::generate_one(hx::sim::family::Selection::All, 20261222, 7);
    assert_eq!(g.file, "prism-007.json");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(&g.file);
    std::fs::write(&path, g.json.to_string()).unwrap();
    let mut o = sim_opts(path.to_str().unwrap(), 2, SearchMode::Parallel);
    o.fidelity = hx::sim::Fidelity::Articulated;
    let mut lines = vec![];
    let out = explore_simulated(&o, &mut |p| lines.push(p.message.clone())).unwrap();
    let m = out
        .model
        .unwrap_or_else(|e| panic!("{e}\n{}", lines.join("\n")));
    let ends: Vec<_> = out
        .trace
        .events
        .iter()
        .filter(|e| e.kind == EventKind::RegraspEnd && e.data.get("recover").is_some())
        .collect();
    let along = |how: &str| {
        ends.iter()
            .any(|e| e.data.get("approach").and_then(|a| a.as_str()) == Some(how))
    };
    assert!(along("centre_bound"), "{ends:?}");
    assert!(
        lines
            .iter()
            .any(|l| l.contains("along its centre-bound direction")),
        "{}",
        lines.join("\n")
    );
    assert_eq!(m.fingers.len(), 4);
    // the ring's first recovery: its normal estimate did not bring touch back, its centre-bound direction did
    let first: Vec<_> = ends
        .iter()
        .filter(|e| e.finger == Some(2))
        .map(|e| e.data["approach"].as_str().unwrap_or_default())
        .collect();
    assert_eq!(first.first(), Some(&"centre_bound"), "{first:?}");
    // that stage-1 slip is taken back, online and in the model: the ring is probed instead
    assert!(
        lines.iter().any(|l| l.contains("normal estimate refuted")),
        "{}",
        lines.join("\n")
    );
    assert!(!m.fingers[2].slipped_stage1 && m.fingers[2].probe.is_some());
    let again = estimate(&out.trace, &o.params.judge(), "trace").unwrap();
    assert_eq!(again, m);
}

/// `probes.frame` = `thumb_gravity` (opt-in): the thumb's first probe tilts its force toward gravity's part
/// perpendicular to its centre-bound direction, down toward the table; with the default palm axes it does not
/// (obj3 seed 2, fingertips hand).
#[test]
fn thumb_gravity_tilts_the_thumb_s_first_probe_toward_the_table() {
    let scene = hx::sim::Scene::new(&hx::sim::SceneOptions::trial(
        "obj3",
        hx::sim::Fidelity::Fingertips,
        2,
    ))
    .unwrap();
    let g = hx::hand::HandSensors::gravity_palm(&scene.hand).unwrap();
    let first_tilt = |frame: ProbeFrame| {
        let mut o = sim_opts("obj3", 2, SearchMode::Parallel);
        o.params.probes.frame = frame;
        let out = explore_simulated(&o, &mut |_| {}).unwrap();
        let m = out.model.unwrap();
        let f_c = nalgebra::Vector3::from(m.fingers[3].initial_force_direction);
        let first = out
            .trace
            .events
            .iter()
            .find(|e| {
                e.kind == EventKind::TrialStart
                    && e.stage == hx::log::msg::Stage::Probe
                    && e.data["searched"] == serde_json::json!([3])
            })
            .expect("a probe of the thumb");
        let d: [f64; 3] = serde_json::from_value(first.data["directions"][3].clone()).unwrap();
        let d = nalgebra::Vector3::from(d);
        let down = (g - f_c * f_c.dot(&g)).normalize();
        (d - f_c * f_c.dot(&d)).normalize().dot(&down)
    };
    let toward = first_tilt(ProbeFrame::ThumbGravity);
    assert!(toward > 0.999, "cosine to gravity's part {toward}");
    let palm = first_tilt(ProbeFrame::PalmAxes);
    assert!(palm < 0.9, "cosine to gravity's part {palm}");
}
