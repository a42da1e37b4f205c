//! Exploration on the synthetic plane hand (quasi-static, fast): accuracy, modes, safety, model file, offline
//! re-estimation. Explorations on the simulated hand are in tests/it/explore_sim.rs.

use hx::explore::synthetic::PlaneHand;
use hx::explore::*;
use hx::log::msg::{Event, EventKind, Fingertips, Stage};
use nalgebra::Vector3;

/// A 6 cm box with vertical faces along the palm's x and y, 8 cm in front of the palm: each finger's
/// centre-bound force is along its face's normal.
fn upright_box() -> (Vec<hx::explore::synthetic::Facet>, nalgebra::Isometry3<f64>) {
    use hx::explore::synthetic::Facet;
    use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
    let face = |p: [f64; 3], n: [f64; 3]| Facet {
        point: Point3::from(p),
        normal: Vector3::from(n),
        half_size: 0.015,
    };
    let facets = vec![
        face([0.03, 0.0, 0.0], [1.0, 0.0, 0.0]),
        face([0.0, 0.03, 0.0], [0.0, 1.0, 0.0]),
        face([-0.03, 0.0, 0.0], [-1.0, 0.0, 0.0]),
        face([0.0, -0.03, 0.0], [0.0, -1.0, 0.0]),
    ];
    let pose = Isometry3::from_parts(
        Translation3::new(0.08, 0.0, 0.05),
        UnitQuaternion::identity(),
    );
    (facets, pose)
}

/// Explores with the plane hand's ground truth (its `HandSensors` hooks) recorded in the model.
fn run(h: &mut PlaneHand, p: &ExploreParams) -> hx::Result<Exploration> {
    let mut lines = vec![];
    let r = explore(h, p, "box", &mut |pr| lines.push(pr.clone()));
    if r.is_ok() {
        assert!(lines.iter().any(|l| l.stage == Stage::Stage1));
        assert!(lines.iter().any(|l| l.stage == Stage::Stage2));
    }
    r
}

fn params(mode: SearchMode) -> ExploreParams {
    let mut p = ExploreParams::default();
    p.stage2.mode = mode;
    p
}

fn paper(mode: SearchMode) -> ExploreParams {
    let mut p = ExploreParams::paper();
    p.stage2.mode = mode;
    p
}

#[test]
fn finds_normals_and_mu_on_a_box() {
    for mode in [SearchMode::Parallel, SearchMode::Sequential] {
        let mut h = PlaneHand::tilted([0.0, 10.0, 0.0], 0.5);
        let ex = run(&mut h, &paper(mode)).unwrap();
        let m = &ex.model;
        let e = m.errors.as_ref().unwrap();
        eprintln!(
            "{:?}: normal err deg {:?}, mu {:?} (err {:?}), {} trials, {:.2} s (s1 {:.2}, s2 {:.2}), disp {:.2} mm",
            mode, e.normal_deg, m.mu, e.mu_abs, m.trials, m.duration.total_s, m.duration.stage1_s,
            m.duration.stage2_s, m.object_displacement.max_m * 1e3
        );
        // index and ring slip (about 40 deg off their normals), middle (10 deg) and thumb do not
        let slipped: Vec<bool> = m.fingers.iter().map(|f| f.slipped_stage1).collect();
        assert_eq!(slipped, vec![true, false, true, false]);
        assert!(
            e.normal_deg[0] < 1.0 && e.normal_deg[2] < 1.0,
            "{:?}",
            e.normal_deg
        );
        assert!(
            (e.normal_deg[1] - 10.0).abs() < 0.5,
            "non-slipping finger keeps its centre-bound normal"
        );
        assert!(e.normal_deg[3] < 1e-6);
        assert!(e.mu_abs.unwrap() <= 0.05, "mu {:?}", m.mu);
        for f in m.fingers.iter().filter(|f| f.slipped_stage1) {
            assert_eq!(f.search.len(), 5);
            let alpha = f.alpha_mu.unwrap();
            assert!(alpha > 0.5f64.atan() - 0.01, "alpha_mu is a slipping angle");
            assert!((f.mu.unwrap() - alpha.tan()).abs() < 1e-15);
        }
        assert_eq!(m.trials, if mode == SearchMode::Parallel { 6 } else { 11 });
        assert!(m.object_displacement.max_m < 1e-12, "fixed object");
    }
}

/// A damped finger slides slowly just beyond its cone: a trial a few degrees outside ends before the slide
/// reaches the slip threshold, so the smallest commanded angle that slipped overestimates the cone, while the
/// sensed force of a slip lies on the cone (both sensed rules; on this flat face the slide-start rule, the
/// default, reads the same cone as the window mean).
#[test]
fn sensed_friction_recovers_mu_when_slides_are_slow() {
    let mu_of = |rule: FrictionRule| {
        let mut h = PlaneHand::tilted([0.0, 10.0, 0.0], 0.5);
        // 0.02 m/s per N beyond the cone: a 1 N force 2 deg outside slides 0.6 mm in a 0.75 s trial
        h.slip_mobility = Some(0.02);
        let mut p = ExploreParams::default();
        p.slip.friction_rule = rule;
        let m = run(&mut h, &p).unwrap().model;
        assert_eq!(m.params.alpha_rule, rule.alpha_rule());
        for f in m.fingers.iter().filter(|f| f.alpha_mu.is_some()) {
            let sensed_steps: Vec<f64> = f.search.iter().filter_map(|s| s.sensed_angle).collect();
            assert_eq!(
                sensed_steps.len(),
                f.search.iter().filter(|s| s.slipped).count(),
                "every stage-2 slip has a sensed angle"
            );
        }
        m.errors.unwrap().mu_abs.unwrap()
    };
    assert_eq!(
        ExploreParams::default().slip.friction_rule,
        FrictionRule::SensedStart
    );
    let commanded = mu_of(FrictionRule::Commanded);
    let sensed = mu_of(FrictionRule::Sensed);
    let start = mu_of(FrictionRule::SensedStart);
    eprintln!("mu error: commanded {commanded:.4}, sensed {sensed:.4}, sensed at the slide start {start:.4}");
    assert!(commanded > 0.05, "the commanded angle is biased high here");
    assert!(sensed < 0.01, "sensed {sensed}");
    assert!(start < 0.01, "sensed at the slide start {start}");
}

#[test]
fn probe_finds_the_normal_of_a_finger_that_did_not_slip() {
    for mode in [SearchMode::Parallel, SearchMode::Sequential] {
        let mut h = PlaneHand::tilted([0.0, 10.0, 0.0], 0.5);
        let ex = run(&mut h, &params(mode)).unwrap();
        let m = &ex.model;
        let e = m.errors.as_ref().unwrap();
        eprintln!(
            "{mode:?} probe: normal err deg {:?}, mu {:?}, {} trials, probes {:.2} s",
            e.normal_deg, m.mu, m.trials, m.duration.probe_s
        );
        let slipped: Vec<bool> = m.fingers.iter().map(|f| f.slipped_stage1).collect();
        assert_eq!(slipped, vec![true, false, true, false]);
        // the middle did not slip (10 deg inside a 26.6 deg cone); its probe gives the normal exactly
        let mid = &m.fingers[1];
        let pr = mid.probe.expect("middle probed");
        assert!(e.normal_deg[1] < 1.0, "{:?}", e.normal_deg);
        assert!(
            pr.tilt > 0.5f64.atan(),
            "the tilt exceeds the cone: {}",
            pr.tilt
        );
        // and it is searched like the stage-1 fingers, with a cone angle above the truth
        assert_eq!(mid.search.len(), 5);
        let alpha = mid.alpha_mu.unwrap();
        assert!(
            alpha > 0.5f64.atan() - 0.01 && alpha < 0.5f64.atan() + 0.06,
            "{alpha}"
        );
        // the thumb, which did not slip, is probed by default and gets its normal; the stage-1 slippers
        // are not probed
        assert!(m.fingers[3].probe.is_some() && m.fingers[0].probe.is_none());
        assert!(e.normal_deg[3] < 1.0, "{:?}", e.normal_deg);
        assert!(e.mu_abs.unwrap() <= 0.05, "mu {:?}", m.mu);
        assert!(m.duration.probe_s > 0.0);
        // every stage-2 trial leaves at least two anchors (`stage2.min_anchors`): in parallel the three
        // searched fingers go in two groups
        let anchors: Vec<usize> = ex
            .trace
            .events
            .iter()
            .filter(|e| e.stage == Stage::Stage2 && e.kind == EventKind::TrialStart)
            .map(|e| e.data["anchors"].as_array().map_or(0, |a| a.len()))
            .collect();
        assert!(
            !anchors.is_empty() && anchors.iter().all(|&k| k >= 2),
            "{anchors:?}"
        );
        // offline re-estimation reproduces the model exactly
        assert_eq!(&estimate(&ex.trace, &params(mode).judge(), "t").unwrap(), m);
    }
}

/// Eq. 2 on a slide 20 deg off the command's tangential part: the commanded direction (the paper) gives a
/// normal error of about atan(tan(theta) sin(20 deg)), theta the command's 50 deg from the normal; the sensed
/// force of the sliding contact, on the cone in the plane of the normal and the slide, gives the normal.
#[test]
fn eq2_on_the_sensed_force_finds_the_normal_of_a_slide_off_the_command() {
    let n = Vector3::z();
    let (t1, t2) = (Vector3::x(), Vector3::y());
    let theta = 50f64.to_radians();
    let commanded = n * theta.cos() + t1 * theta.sin();
    let phi = 20f64.to_radians();
    let slide = t1 * phi.cos() + t2 * phi.sin();
    let mu = 0.4;
    let sensed = (n + slide * mu) * 2.0;
    let tips: Vec<Fingertips> = (0..30)
        .map(|k| Fingertips {
            t: k as f64 * 1e-3,
            position: vec![[0.0; 3]; 2],
            force: vec![[sensed.x, sensed.y, sensed.z], [0.0, 0.0, 1.0]],
            touch: vec![true; 2],
        })
        .collect();
    let slip = Slip {
        d: slide * 1.5e-3,
        t: 0.029,
        t_ref: 0.0,
    };
    let angle = |rule: bool| {
        let (_, nrm) = slip_normal(&tips, 0, &commanded, Some(slip), rule).unwrap();
        nrm.angle(&n).to_degrees()
    };
    let expected = (theta.tan() * phi.sin()).atan().to_degrees();
    assert!(
        (angle(false) - expected).abs() < 0.5,
        "{} vs {expected}",
        angle(false)
    );
    assert!(angle(false) > 20.0);
    assert!(angle(true) < 1e-6, "{}", angle(true));
    // without a touching reading in the window the sensed rule falls back to the command
    let mut free = tips.clone();
    for s in &mut free {
        s.touch[0] = false;
    }
    let (_, nrm) = slip_normal(&free, 0, &commanded, Some(slip), true).unwrap();
    assert!((nrm.angle(&n).to_degrees() - angle(false)).abs() < 1e-9);
}

#[test]
fn probe_of_the_thumb_is_judged_against_the_other_fingers() {
    let mut h = PlaneHand::tilted([0.0, 10.0, 0.0], 0.5);
    // the thumb's facet turned 12 deg: it does not slip under the centre-bound force
    let n = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), 12f64.to_radians())
        * -Vector3::y();
    h.facets[3].normal = n;
    let mut p = params(SearchMode::Parallel);
    p.probes.fingers = ProbeFingers::FingersAndThumb;
    let ex = run(&mut h, &p).unwrap();
    let m = &ex.model;
    let e = m.errors.as_ref().unwrap();
    eprintln!(
        "thumb probe: normal err deg {:?}, mu {:?}",
        e.normal_deg, m.mu
    );
    assert!(!m.fingers[3].slipped_stage1);
    assert!(m.fingers[3].probe.is_some());
    assert!(e.normal_deg[3] < 1.0, "{:?}", e.normal_deg);
    // the probed thumb gets a normal, no search and no cone estimate (it presses along f_c again)
    assert!(m.fingers[3].search.is_empty() && m.fingers[3].alpha_mu.is_none());
    assert!(m.fingers[3].mu.is_none() && m.mu.is_some());
    let probe_starts: Vec<&Event> = ex
        .trace
        .events
        .iter()
        .filter(|e| e.stage == Stage::Probe && e.kind == EventKind::TrialStart)
        .collect();
    let thumb_probe = probe_starts
        .iter()
        .find(|e| e.data["searched"] == serde_json::json!([3]))
        .expect("a thumb probe");
    assert_eq!(thumb_probe.data["anchors"], serde_json::json!([0, 1, 2]));
    assert_eq!(&estimate(&ex.trace, &p.judge(), "t").unwrap(), m);
}

fn tips(t: f64, pts: &[[f64; 3]], touch: [bool; 4]) -> Fingertips {
    Fingertips {
        t,
        position: pts.to_vec(),
        force: vec![[0.0; 3]; 4],
        touch: touch.to_vec(),
    }
}

/// Four contacts of an obj1-like grasp, turned by `deg` about the vertical through `(0.01, 0, 0)`.
fn turned(deg: f64) -> Vec<[f64; 3]> {
    let p0 = [
        [0.035, 0.028, 0.0],
        [0.036, 0.0, 0.0],
        [0.027, -0.028, 0.0],
        [-0.035, 0.0, 0.0],
    ];
    let r = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), deg.to_radians());
    let c = Vector3::new(0.01, 0.0, 0.0);
    p0.iter()
        .map(|p| {
            let q = r * (Vector3::new(p[0], p[1], p[2]) - c) + c;
            [q.x, q.y, q.z]
        })
        .collect()
}

/// `reading_slips` of a stage-1 reading: index, middle and ring judged against the thumb, a_slip 1.3 mm.
fn stage1_slips(
    r: &Fingertips,
    s: &Fingertips,
    slipped: &[bool],
    judged: &dyn Fn(usize) -> bool,
    checks: &SlipChecks,
) -> Vec<(usize, Vector3<f64>)> {
    reading_slips(r, s, &[0, 1, 2], &[3], slipped, judged, 1.3e-3, checks)
}

#[test]
fn object_rotation_after_a_slip_is_not_a_slip_of_the_fingers_still_holding() {
    // the index (0) slips 2 mm, then the object turns 2 deg: relative to the thumb the middle (1) and the
    // ring (2) move about 1.2-2 mm; relative to the fingers still holding they do not
    let r = tips(0.0, &turned(0.0), [true; 4]);
    let mut p = turned(2.0);
    p[0][1] += 0.002;
    let s = tips(0.1, &p, [true; 4]);
    let none = [false; 4];
    let all = |_: usize| true;
    let paper = stage1_slips(&r, &s, &none, &all, &SlipChecks::default());
    assert!(paper.iter().any(|(i, _)| *i == 1 || *i == 2), "{paper:?}");
    // with the holding confirmation, once the index is known to slip, only the index slips
    let after_index = [true, false, false, false];
    let hold = stage1_slips(
        &r,
        &s,
        &after_index,
        &all,
        &SlipChecks {
            holding: true,
            ..Default::default()
        },
    );
    assert!(hold.is_empty(), "{hold:?}");
    // a finger already slipped or no longer judged is not reported again
    let first = stage1_slips(
        &r,
        &s,
        &none,
        &|i| i == 0,
        &SlipChecks {
            holding: true,
            ..Default::default()
        },
    );
    assert_eq!(first.iter().map(|x| x.0).collect::<Vec<_>>(), vec![0]);
}

#[test]
fn an_apparent_slip_against_the_force_is_no_slip_with_the_coulomb_check() {
    // the object turns 2 deg: relative to the thumb the middle and ring "move" > 1.3 mm along +y
    let r = tips(0.0, &turned(0.0), [true; 4]);
    let s = tips(0.1, &turned(2.0), [true; 4]);
    let none = [false; 4];
    let all = |_: usize| true;
    let plain = stage1_slips(&r, &s, &none, &all, &SlipChecks::default());
    assert!(!plain.is_empty());
    // forces whose side the apparent motions are against: no slip; along it: the same slips
    let against: Vec<Vector3<f64>> =
        plain
            .iter()
            .fold(vec![Vector3::new(-1.0, 0.0, 0.0); 4], |mut f, (i, d)| {
                f[*i] = -d.normalize() + Vector3::new(-1.0, 0.0, 0.0) * 0.1;
                f
            });
    let along: Vec<Vector3<f64>> = against.iter().map(|f| -f).collect();
    let judge = |forces: &[Vector3<f64>]| {
        stage1_slips(
            &r,
            &s,
            &none,
            &all,
            &SlipChecks {
                coulomb: Some(forces),
                ..Default::default()
            },
        )
    };
    let c = judge(&against);
    assert!(c.is_empty(), "{c:?}");
    let c = judge(&along);
    assert_eq!(c.len(), plain.len());
    assert!(coulomb_consistent(
        &Vector3::new(0.3, 0.0, -1.0),
        &Vector3::new(1.0, 0.0, 0.0)
    ));
    assert!(!coulomb_consistent(
        &Vector3::new(0.3, 0.0, -1.0),
        &Vector3::new(-1.0, 0.0, 0.0)
    ));
}

#[test]
fn an_apparent_slip_that_an_anchor_s_own_slide_explains_is_no_slip_with_the_anchor_check() {
    let r = tips(0.0, &turned(0.0), [true; 4]);
    let none = [false; 4];
    let all = |_: usize| true;
    let judge = |s: &Fingertips, searched: &[usize], anchors: &[usize], check: bool| {
        reading_slips(
            &r,
            s,
            searched,
            anchors,
            &none,
            &all,
            1.3e-3,
            &SlipChecks {
                anchor: check,
                ..Default::default()
            },
        )
        .into_iter()
        .map(|x| x.0)
        .collect::<Vec<_>>()
    };
    // stage 1: the thumb (3), the only anchor, slides 2.9 mm along its surface; the judged fingers hold
    let mut p = turned(0.0);
    p[3][1] += 2.9e-3;
    let thumb_slid = tips(0.1, &p, [true; 4]);
    assert_eq!(judge(&thumb_slid, &[0, 1, 2], &[3], false), vec![0, 1, 2]);
    assert!(judge(&thumb_slid, &[0, 1, 2], &[3], true).is_empty());
    assert_eq!(
        anchor_slip(&r, &thumb_slid, 0, &[3], &[1, 2], 1.3e-3),
        Some(3)
    );
    // ... and when the index slides too, the index is still a slip
    p[0][2] += 2.0e-3;
    let both = tips(0.2, &p, [true; 4]);
    assert!(judge(&both, &[0, 1, 2], &[3], true).contains(&0));
    // a probe: the ring (2) is judged against three anchors, one of which (the middle, 1) slides
    let mut q = turned(0.0);
    q[1][1] += 3.0e-3;
    let middle_slid = tips(0.1, &q, [true; 4]);
    assert_eq!(judge(&middle_slid, &[2], &[0, 1, 3], false), vec![2]);
    assert!(judge(&middle_slid, &[2], &[0, 1, 3], true).is_empty());
    // a true slip with every anchor holding is a slip with the check as without it
    let mut t = turned(0.0);
    t[2][1] -= 1.6e-3;
    let ring_slid = tips(0.1, &t, [true; 4]);
    assert_eq!(judge(&ring_slid, &[2], &[0, 1, 3], true), vec![2]);
    assert_eq!(judge(&ring_slid, &[0, 1, 2], &[3], true), vec![2]);
    // a rigid motion of the whole object is no slip, and no anchor is blamed for it
    let moved = tips(0.1, &turned(1.5), [true; 4]);
    assert_eq!(anchor_slip(&r, &moved, 0, &[3], &[1, 2], 1.3e-3), None);
    // without a rest of the group in touch, no anchor can be blamed
    let lone = tips(0.1, &p, [true, false, false, true]);
    assert_eq!(anchor_slip(&r, &lone, 0, &[3], &[1, 2], 1.3e-3), None);
}

#[test]
fn refined_slip_averages_the_noise_of_the_slide() {
    // the index slides 1.8 mm along u over 20 readings; 0.05 mm of noise per axis on every reading
    let u = Vector3::new(0.3, -0.9, 0.2).normalize();
    let base = turned(0.0);
    let anchors = [1, 2, 3];
    let (mut raw, mut fit) = (vec![], vec![]);
    for seed in 1..=20u64 {
        let mut state = seed;
        let mut noisy = |v: f64| v + (splitmix(&mut state) - 0.5) * 2.0 * 0.05e-3 * 3f64.sqrt();
        let mut samples = vec![];
        for k in 0..=20 {
            let mut p = base.clone();
            for q in p.iter_mut() {
                for c in q.iter_mut() {
                    *c = noisy(*c);
                }
            }
            let s = u * (1.8e-3 * k as f64 / 20.0);
            for (c, ds) in p[0].iter_mut().zip(s.iter()) {
                *c += ds;
            }
            samples.push(tips(k as f64 * 1e-3, &p, [true; 4]));
        }
        let last = samples.len() - 1;
        let d = slip_relative(&samples[0], &samples[last], 0, &anchors, 1.3e-3).expect("a slip");
        let r = refined_slip(&samples, 0.0, samples[last].t, 0, &anchors, &d);
        assert!(
            (r.norm() - d.norm()).abs() < 1e-12,
            "the magnitude is the detected one"
        );
        raw.push(math::angle_between(&d, &u).to_degrees());
        fit.push(math::angle_between(&r, &u).to_degrees());
        if seed == 1 {
            // too few readings: the detected displacement
            let two = [samples[0].clone(), samples[last].clone()];
            assert_eq!(refined_slip(&two, 0.0, samples[last].t, 0, &anchors, &d), d);
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    eprintln!(
        "slip direction error: raw {:.2} deg, refined {:.2} deg (mean of 20)",
        mean(&raw),
        mean(&fit)
    );
    assert!(mean(&fit) < 0.7 * mean(&raw) && mean(&fit) < 3.5);
}

#[test]
fn a_reading_without_touch_is_no_slip() {
    // a finger losing touch reports its tip centre, a tip radius (here 14 mm) off its contact point
    let r = tips(0.0, &turned(0.0), [true; 4]);
    let mut p = turned(0.0);
    p[3][0] -= 0.014;
    let off = tips(0.1, &p, [true, true, true, false]);
    for i in 0..3 {
        assert!(slip_at(&r, &off, i, 3, 1.3e-3).is_none());
        assert!(slip_relative(&r, &off, i, &[1, 2, 3], 1.3e-3).is_none());
    }
    assert!(slip_relative(&r, &off, 3, &[0, 1, 2], 1.3e-3).is_none());
    let on = tips(0.1, &p, [true; 4]);
    assert!(slip_at(&r, &on, 0, 3, 1.3e-3).is_some());
    assert!(!is_reference(&off, 0.0, 0.0) && is_reference(&on, 0.0, 0.0));
}

#[test]
fn extensions_reestimate_exactly_and_the_paper_is_unchanged() {
    for p in [
        {
            let mut p = params(SearchMode::Parallel);
            p.slip.holding_check = true;
            p.regrasp.target = RegraspTarget::BeforeTrial;
            p.probes.fingers = ProbeFingers::FingersAndThumb;
            p.stage1.mode = Stage1Mode::Rounds;
            p
        },
        {
            let mut p = params(SearchMode::Parallel);
            p.balance.force_min_normal = 0.3;
            p.slip.coulomb_check = true;
            p.probes.order = ProbeOrder::ConeFirst {
                margin: 4f64.to_radians(),
            };
            p.stage1.after_slip_s = Some(0.3);
            p
        },
        paper(SearchMode::Sequential),
    ] {
        let mut h = PlaneHand::tilted([0.0, 10.0, 5.0], 0.5);
        h.mobility = 0.001;
        h.table_friction = 0.3;
        let ex = run(&mut h, &p).unwrap();
        let back = estimate(&ex.trace, &p.judge(), "t").unwrap();
        assert_eq!(back, ex.model);
        // through the log too
        let dir = tempfile::tempdir().unwrap();
        let log = dir.path().join("x.mcap");
        write_log(&log, &ex.trace, &hx::log::RunInfo::new("test")).unwrap();
        assert_eq!(
            reestimate(&log, &ReestimateParams::default()).unwrap(),
            ex.model
        );
        let probed = ex
            .model
            .fingers
            .iter()
            .filter(|f| f.probe.is_some())
            .count();
        if p.probes.fingers.any() {
            assert!(probed >= 1);
        } else {
            assert_eq!(probed, 0);
            assert!(ex.trace.events.iter().all(|e| e.stage != Stage::Probe));
        }
    }
}

#[test]
fn parallel_is_faster_with_the_same_decisions() {
    let mut a = PlaneHand::tilted([-15.0, 5.0, 20.0], 0.4);
    let mut b = a.clone();
    let pa = run(&mut a, &params(SearchMode::Parallel)).unwrap().model;
    let sb = run(&mut b, &params(SearchMode::Sequential)).unwrap().model;
    eprintln!(
        "parallel {:.2} s ({} trials), sequential {:.2} s ({} trials)",
        pa.duration.total_s, pa.trials, sb.duration.total_s, sb.trials
    );
    assert!(pa.duration.stage2_s < sb.duration.stage2_s);
    assert!(pa.trials < sb.trials);
    for (x, y) in pa.fingers.iter().zip(&sb.fingers) {
        let sx: Vec<bool> = x.search.iter().map(|s| s.slipped).collect();
        let sy: Vec<bool> = y.search.iter().map(|s| s.slipped).collect();
        assert_eq!(sx, sy, "{}", x.name);
        // the same angles; the sensed ones are means over readings at other times (rounding)
        match (x.alpha_mu, y.alpha_mu) {
            (Some(ax), Some(ay)) => assert!((ax - ay).abs() < 1e-12, "{}: {ax} {ay}", x.name),
            (ax, ay) => assert_eq!(ax, ay, "{}", x.name),
        }
    }
    assert!(pa.errors.unwrap().mu_abs.unwrap() <= 0.05);
}

#[test]
fn mobile_object_and_skewed_slips_stay_accurate() {
    let mut h = PlaneHand::tilted([0.0, 10.0, 5.0], 0.6);
    h.rotate(0.1, -0.2, 0.3);
    h.mobility = 0.001;
    h.table_friction = 0.3;
    h.slip_skew = 2f64.to_radians();
    let m = run(&mut h, &params(SearchMode::Parallel)).unwrap().model;
    let e = m.errors.unwrap();
    eprintln!(
        "mobile: normal err {:?}, mu err {:?}, disp {:.3} mm",
        e.normal_deg,
        e.mu_abs,
        m.object_displacement.max_m * 1e3
    );
    assert!(e.normal_deg[0] < 5.0 && e.normal_deg[2] < 5.0);
    assert!(m.object_displacement.max_m > 1e-4, "the object did move");
    assert!(e.mu_abs.unwrap() <= 0.06);
    assert!(m.object_displacement.max_m < 5e-3);
}

#[test]
fn no_slip_means_no_search_and_unknown_mu() {
    let mut h = PlaneHand::tilted([40.0, 0.0, -40.0], 0.5);
    let m = run(&mut h, &paper(SearchMode::Parallel)).unwrap().model;
    assert!(m
        .fingers
        .iter()
        .all(|f| !f.slipped_stage1 && f.search.is_empty()));
    assert_eq!(m.mu, None);
    assert_eq!(m.trials, 1);
    assert!(
        (m.duration.stage1_s - 3.0).abs() < 0.05,
        "held the full 3 s: {}",
        m.duration.stage1_s
    );
}

#[test]
fn object_moving_too_far_stops_without_a_model() {
    let mut h = PlaneHand::tilted([0.0, 10.0, 0.0], 0.5);
    h.mobility = 0.2;
    h.table_friction = 0.0;
    let mut p = ExploreParams::default();
    p.safety.max_object_displacement = 0.5e-3;
    p.balance.force_min = 1.0;
    p.balance.force_max = 1.0; // equal magnitudes: the three fingers outpush the thumb
    let mut trace = Trace::default();
    let e = explore_into(&mut h, &p, "box", &mut trace, &mut |_| {}).unwrap_err();
    assert_eq!(e.exit_code(), 1);
    assert!(e.to_string().contains("object moved"), "{e}");
    assert!(trace.events.iter().any(|e| e.kind == EventKind::Abort));
    let r = estimate(&trace, &p.judge(), "x.mcap").unwrap_err();
    assert!(r.to_string().contains("aborted"), "{r}");
}

#[test]
fn finger_sliding_off_its_facet_stops_without_recovery() {
    let mut h = PlaneHand::tilted([0.0, 10.0, 0.0], 0.5);
    h.facets[0].half_size = 0.0015; // slides off before the slip threshold is far behind
    let mut p = ExploreParams::default();
    p.slip.threshold = 3e-3;
    p.safety.recover_timeout_s = None;
    let e = run(&mut h, &p).unwrap_err();
    assert!(e.to_string().contains("lost touch"), "{e}");
}

/// With recovery (the default) a finger that loses touch is re-approached: at mu = 1 no finger slips under
/// the centre-bound forces, so every one is probed 60 deg off its centre-bound direction, which for the
/// index (40 deg off its normal) at some azimuth points out of its face: it lifts off. The trial ends, the
/// finger re-approaches along its normal estimate and touches again, and the exploration goes on to a
/// model, which the trace reproduces exactly.
#[test]
fn finger_lifting_off_its_facet_is_recovered() {
    let mut h = PlaneHand::tilted([0.0, 10.0, 0.0], 1.0);
    let p = ExploreParams::default();
    let ex = match run(&mut h, &p) {
        Ok(ex) => ex,
        Err(e) => panic!("{e}"),
    };
    let recovers: Vec<&Event> = ex
        .trace
        .events
        .iter()
        .filter(|e| e.kind == EventKind::RegraspEnd && e.data.get("recover").is_some())
        .collect();
    assert!(!recovers.is_empty(), "a recovery was logged");
    assert!(
        recovers.iter().any(|e| e.finger == Some(0)),
        "the index recovered"
    );
    assert!(ex.trace.events.iter().any(|e| e.kind == EventKind::TrialEnd
        && e.data.get("reason").and_then(|r| r.as_str()) == Some("lost_touch")));
    let again = estimate(&ex.trace, &p.judge(), "trace").unwrap();
    assert_eq!(again, ex.model);
    // without recovery the same run stops
    let mut q = p;
    q.safety.recover_timeout_s = None;
    let e = run(&mut PlaneHand::tilted([0.0, 10.0, 0.0], 1.0), &q).unwrap_err();
    assert!(e.to_string().contains("lost touch"), "{e}");
}

#[test]
fn trace_roundtrip_reproduces_the_model_exactly() {
    let mut h = PlaneHand::tilted([-15.0, 5.0, 20.0], 0.4);
    let p = params(SearchMode::Parallel);
    let ex = run(&mut h, &p).unwrap();
    let text = serde_json::to_string(&ex.trace).unwrap();
    let back: Trace = serde_json::from_str(&text).unwrap();
    let m = estimate(&back, &p.judge(), "trace").unwrap();
    assert_eq!(m, ex.model);
    // a larger threshold can only see fewer slips
    let mut q = p.judge();
    q.slip_threshold = 1.0;
    let m2 = estimate(&back, &q, "trace").unwrap();
    assert!(m2.fingers.iter().all(|f| !f.slipped_stage1));
}

#[test]
fn model_file_roundtrip_and_validation() {
    let mut h = PlaneHand::tilted([0.0, 10.0, 0.0], 0.5);
    let m = run(&mut h, &params(SearchMode::Parallel)).unwrap().model;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("contact.json");
    m.save(&path).unwrap();
    assert_eq!(ContactModel::load(&path).unwrap(), m);

    let text = std::fs::read_to_string(&path).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let bad = |v: &serde_json::Value, field: &str| {
        let p = dir.path().join("bad.json");
        std::fs::write(&p, serde_json::to_string(v).unwrap()).unwrap();
        let e = ContactModel::load(&p).unwrap_err();
        let s = e.to_string();
        assert!(s.contains("bad.json") && s.contains(field), "{s}");
        assert_eq!(e.exit_code(), 2);
    };
    let mut w = v.clone();
    w["fingers"][1]["normal"] = serde_json::json!([0.0, 2.0, 0.0]);
    bad(&w, "fingers[1].normal");
    let mut w = v.clone();
    w["fingers"].as_array_mut().unwrap().pop();
    bad(&w, "fingers");
    let mut w = v.clone();
    w["version"] = serde_json::json!(7);
    bad(&w, "version");
    let mut w = v.clone();
    w["params"]["alpha_rule"] = serde_json::json!("smallest");
    bad(&w, "params.alpha_rule");
    let mut w = v.clone();
    w["fingers"][0]["search"][0]["sensed_angle"] = serde_json::json!(4.0);
    bad(&w, "fingers[0].search[0].sensed_angle");
    // a file without `alpha_rule` (before the sensed rule) reads as the commanded rule
    let mut w = v.clone();
    w["params"].as_object_mut().unwrap().remove("alpha_rule");
    let p = dir.path().join("old.json");
    std::fs::write(&p, serde_json::to_string(&w).unwrap()).unwrap();
    assert_eq!(
        ContactModel::load(&p).unwrap().params.alpha_rule,
        "commanded-min"
    );
    // NaN cannot be written in JSON; a string or null where a number belongs is a parse error naming the file
    v["mu"] = serde_json::json!("NaN");
    let p = dir.path().join("nan.json");
    std::fs::write(&p, serde_json::to_string(&v).unwrap()).unwrap();
    let e = ContactModel::load(&p).unwrap_err();
    assert!(e.to_string().contains("nan.json"), "{e}");
    let mut m2 = m.clone();
    m2.fingers[0].contact_palm[1] = f64::NAN;
    let e = m2.save(&dir.path().join("x.json")).unwrap_err();
    assert!(e.to_string().contains("fingers[0].contact_palm"), "{e}");
    assert!(!dir.path().join("x.json").exists());
}

#[test]
fn centre_bound_first_force_points_to_the_virtual_frame_origin() {
    let mut h = PlaneHand::tilted([0.0, 10.0, 0.0], 0.5);
    let m = run(&mut h, &params(SearchMode::Parallel)).unwrap().model;
    let pts: Vec<nalgebra::Point3<f64>> = m.fingers.iter().map(|f| f.contact_palm.into()).collect();
    let c: nalgebra::Point3<f64> = hx::frame::virtual_frame(&pts, hx::frame::Centre::MidRange)
        .unwrap()
        .translation
        .vector
        .into();
    for (f, p) in m.fingers.iter().zip(&pts) {
        let d = Vector3::from(f.initial_force_direction);
        assert!((d - (c - p).normalize()).norm() < 1e-12);
    }
}

fn logged(dir: &std::path::Path) -> (std::path::PathBuf, Exploration) {
    let mut h = PlaneHand::tilted([-15.0, 5.0, 20.0], 0.4);
    h.rotate(0.05, -0.1, 0.15);
    h.mobility = 0.001;
    let ex = run(&mut h, &params(SearchMode::Parallel)).unwrap();
    let path = dir.join("explore.mcap");
    write_log(&path, &ex.trace, &hx::log::RunInfo::new("test")).unwrap();
    (path, ex)
}

/// A log written before `friction_rule` was recorded is re-estimated by its `sensed_friction` flag (the
/// window-mean rule, `sensed-median`); `--friction-from` overrides either.
#[test]
fn a_log_without_friction_rule_is_re_estimated_by_its_sensed_friction_flag() {
    let dir = tempfile::tempdir().unwrap();
    let (_, ex) = logged(dir.path());
    assert_eq!(ex.model.params.alpha_rule, "sensed-start-median");
    let mut old = ex.trace.clone();
    let start = old
        .events
        .iter_mut()
        .find(|e| e.kind == EventKind::Start)
        .unwrap();
    assert!(start.data["friction_rule"].is_string());
    start.data.as_object_mut().unwrap().remove("friction_rule");
    let m = reestimate_trace(&old, &ReestimateParams::default(), "old.mcap").unwrap();
    assert_eq!(m.params.alpha_rule, "sensed-median");
    let back = reestimate_trace(
        &old,
        &ReestimateParams {
            friction: Some(FrictionRule::SensedStart),
            ..Default::default()
        },
        "old.mcap",
    )
    .unwrap();
    assert_eq!(back, ex.model);
}

#[test]
fn log_reestimation_reproduces_the_online_model_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let (path, ex) = logged(dir.path());
    let back = read_log(&path).unwrap();
    assert_eq!(back, ex.trace);
    let m = reestimate(&path, &ReestimateParams::default()).unwrap();
    assert_eq!(m, ex.model);
    let same = reestimate(
        &path,
        &ReestimateParams {
            slip_threshold: Some(1.3e-3),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(same, ex.model);
    // a lower threshold sees the slips earlier: same decisions here, other slip vectors
    let low = reestimate(
        &path,
        &ReestimateParams {
            slip_threshold: Some(0.8e-3),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(low.params.slip_threshold, 0.8e-3);
    let sv = |m: &ContactModel| m.fingers.iter().map(|f| f.slip_vector).collect::<Vec<_>>();
    assert_ne!(sv(&low), sv(&ex.model));
    for f in low.fingers.iter().filter_map(|f| f.slip_vector) {
        let d = Vector3::from(f).norm();
        assert!(d > 0.8e-3 && d < 1.0e-3, "{d}");
    }
}

#[test]
fn bad_and_foreign_logs_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let (_, ex) = logged(dir.path());
    // no /events channel
    let p = dir.path().join("foreign.mcap");
    let mut w = hx::log::LogWriter::create_json(&p, &hx::log::RunInfo::new("other")).unwrap();
    let ch = w.channel::<hx::log::msg::Pose>("/object/marker").unwrap();
    w.write(
        ch,
        0.0,
        &hx::log::msg::Pose::from_isometry(0.0, &nalgebra::Isometry3::identity()),
    )
    .unwrap();
    w.finish().unwrap();
    let e = reestimate(&p, &ReestimateParams::default()).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(
        e.to_string().contains("foreign.mcap") && e.to_string().contains("/hand/tips"),
        "{e}"
    );
    // wrong finger count
    let mut t = ex.trace.clone();
    for s in t.tips.iter_mut().skip(10) {
        s.position.pop();
        s.force.pop();
        s.touch.pop();
    }
    // (a version-2 log: the missing finger's wrench channel has fewer messages than /hand/tips)
    let p = dir.path().join("three.mcap");
    write_log(&p, &t, &hx::log::RunInfo::new("test")).unwrap();
    let e = reestimate(&p, &ReestimateParams::default()).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(
        e.to_string().contains("three.mcap")
            && e.to_string().contains("/hand/thumb/wrench")
            && e.to_string().contains("one message per /hand/tips message"),
        "{e}"
    );
    // (a version-1 log: the estimate's finger count check)
    let p = dir.path().join("three-v1.mcap");
    hx::explore::write_log_in(
        &p,
        &t,
        &hx::log::RunInfo::new("test"),
        hx::log::LogFormat::Json,
    )
    .unwrap();
    let e = reestimate(&p, &ReestimateParams::default()).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(
        e.to_string().contains("three-v1.mcap") && e.to_string().contains("4 fingers"),
        "{e}"
    );
    // cut before the end
    let mut t = ex.trace.clone();
    t.events.retain(|e| e.kind != EventKind::End);
    let p = dir.path().join("cut.mcap");
    write_log(&p, &t, &hx::log::RunInfo::new("test")).unwrap();
    let e = reestimate(&p, &ReestimateParams::default()).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("end"), "{e}");
    // not an MCAP file
    let p = dir.path().join("junk.mcap");
    std::fs::write(&p, b"not mcap").unwrap();
    let e = reestimate(&p, &ReestimateParams::default()).unwrap_err();
    assert_eq!(e.exit_code(), 2);
}

#[test]
fn cli_reestimates_from_a_log() {
    let dir = tempfile::tempdir().unwrap();
    let (path, ex) = logged(dir.path());
    let out = dir.path().join("contact.json");
    let r = assert_cmd::Command::cargo_bin("hx")
        .unwrap()
        .args(["explore", "--log"])
        .arg(&path)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let text = String::from_utf8_lossy(&r.stdout);
    assert!(text.contains("mu = ") && text.contains("deg"), "{text}");
    assert_eq!(ContactModel::load(&out).unwrap(), ex.model);
    // another threshold, in mm and in metres: the same
    let o1 = dir.path().join("a.json");
    let o2 = dir.path().join("b.json");
    for (v, o) in [("1.0mm", &o1), ("0.001", &o2)] {
        let r = assert_cmd::Command::cargo_bin("hx")
            .unwrap()
            .args(["explore", "--slip-threshold", v, "--log"])
            .arg(&path)
            .arg("-o")
            .arg(o)
            .output()
            .unwrap();
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    }
    let a = ContactModel::load(&o1).unwrap();
    assert_eq!(a, ContactModel::load(&o2).unwrap());
    assert!((a.params.slip_threshold - 1e-3).abs() < 1e-15);
    // bad threshold, missing log: exit 2, nothing written
    let o3 = dir.path().join("c.json");
    let r = assert_cmd::Command::cargo_bin("hx")
        .unwrap()
        .args(["explore", "--slip-threshold", "fast", "--log"])
        .arg(&path)
        .arg("-o")
        .arg(&o3)
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("--slip-threshold"));
    let r = assert_cmd::Command::cargo_bin("hx")
        .unwrap()
        .args(["explore", "--log"])
        .arg(dir.path().join("missing.mcap"))
        .arg("-o")
        .arg(&o3)
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert!(!o3.exists());
}

/// SplitMix64, for the seeded synthetic campaign.
fn splitmix(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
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

/// Three synthetic "objects" (facet tilt families) x 10 seeds (random tilts, mu, object turn, skew), both
/// modes: the bar measured on the synthetic hand.
#[test]
fn synthetic_campaign_meets_the_bar() {
    let families: [([f64; 3], f64); 3] = [
        ([0.0, 10.0, 0.0], 0.5),
        ([-15.0, 5.0, 20.0], 0.4),
        ([-10.0, -5.0, 10.0], 0.7),
    ];
    for (k, (tilts, mu)) in families.iter().enumerate() {
        let mut normal_err = vec![];
        let mut mu_err = vec![];
        let mut disp: f64 = 0.0;
        let mut times = [vec![], vec![]];
        for seed in 0..10u64 {
            let mut s = seed * 7919 + k as u64;
            let jitter: Vec<f64> = (0..3).map(|_| (splitmix(&mut s) - 0.5) * 6.0).collect();
            let t = [
                tilts[0] + jitter[0],
                tilts[1] + jitter[1],
                tilts[2] + jitter[2],
            ];
            let m = mu + (splitmix(&mut s) - 0.5) * 0.1;
            let mut h = PlaneHand::tilted(t, m);
            h.rotate(
                (splitmix(&mut s) - 0.5) * 0.2,
                (splitmix(&mut s) - 0.5) * 0.2,
                (splitmix(&mut s) - 0.5) * 0.2,
            );
            h.slip_skew = (splitmix(&mut s) - 0.5) * 2f64.to_radians();
            h.mobility = 0.001;
            let mut results = vec![];
            for (j, mode) in [SearchMode::Parallel, SearchMode::Sequential]
                .into_iter()
                .enumerate()
            {
                let mut hh = h.clone();
                let model = run(&mut hh, &params(mode)).unwrap().model;
                times[j].push(model.duration.total_s);
                results.push(model);
            }
            let model = &results[0];
            let e = model.errors.as_ref().unwrap();
            normal_err.extend(e.normal_deg.iter().copied());
            if let Some(x) = e.mu_abs {
                mu_err.push(x);
            }
            disp = disp.max(model.object_displacement.max_m);
        }
        let mu_max = mu_err.iter().copied().fold(0.0, f64::max);
        eprintln!(
            "family {k}: normal error median {:.2} deg (max {:.2}), mu error median {:.3} max {:.3} ({} runs with mu), \
             displacement max {:.2} mm, sim time median parallel {:.2} s, sequential {:.2} s",
            median(normal_err.clone()),
            normal_err.iter().copied().fold(0.0, f64::max),
            median(mu_err.clone()),
            mu_max,
            mu_err.len(),
            disp * 1e3,
            median(times[0].clone()),
            median(times[1].clone())
        );
        assert!(median(normal_err) <= 5.0);
        assert!(mu_max <= 0.05);
        assert!(disp <= 5e-3);
        assert!(median(times[0].clone()) <= 30.0);
    }
}

#[test]
fn anchors_moved_judges_the_absolute_motion_of_touching_anchors() {
    let p0 = turned(0.0);
    let r = tips(0.0, &p0, [true; 4]);
    let mut p1 = p0.clone();
    p1[3][1] += 1.6e-3; // the thumb (an anchor) moved 1.6 mm
    assert!(anchors_moved(&r, &tips(0.1, &p1, [true; 4]), &[3], 1.5e-3));
    assert!(!anchors_moved(&r, &tips(0.1, &p1, [true; 4]), &[3], 1.7e-3));
    // the same motion of a judged finger (not an anchor) is no object motion
    assert!(!anchors_moved(
        &r,
        &tips(0.1, &p1, [true; 4]),
        &[0, 1, 2],
        1.5e-3
    ));
    // a reading without touch (a tip centre, not a contact point) is not judged
    assert!(!anchors_moved(
        &r,
        &tips(0.1, &p1, [true, true, true, false]),
        &[3],
        1.5e-3
    ));
}

/// A box-like grasp (mu 0.5) on a table without friction: the object slides under any net force.
fn sliding_box(tilts: [f64; 3]) -> PlaneHand {
    let mut h = PlaneHand::tilted(tilts, 0.5);
    h.mobility = 0.002;
    h.table_friction = 0.0;
    h
}

#[test]
fn a_trial_pushing_the_object_ends_at_the_motion_limit() {
    // equal magnitudes (no balance): the three fingers outpush the thumb and the object slides
    let push = |limit: Option<f64>| {
        let mut h = sliding_box([0.0, 10.0, 0.0]);
        let mut p = ExploreParams::default();
        p.balance.force_min = 1.0;
        p.balance.force_max = 1.0;
        p.stage2.motion_limit = limit;
        let mut trace = Trace::default();
        let r = explore_into(&mut h, &p, "box", &mut trace, &mut |_| {});
        (r, trace, p)
    };
    let (r, trace, _) = push(None);
    let e = r.unwrap_err();
    assert!(e.to_string().contains("object moved"), "{e}");
    assert!(trace
        .events
        .iter()
        .all(|e| e.data.get("reason").is_none() || e.kind == EventKind::Abort));
    let (r, trace, p) = push(Some(1.5e-3));
    let ends: Vec<usize> = (0..trace.events.len())
        .filter(|&k| {
            trace.events[k].kind == EventKind::TrialEnd
                && trace.events[k].data["reason"] == "object_moved"
        })
        .collect();
    eprintln!(
        "guarded trial ends: {}; outcome {:?}",
        ends.len(),
        r.as_ref().map(|m| m.object_displacement.max_m)
    );
    assert!(!ends.is_empty());
    // each guarded end: the thumb (an anchor in every trial here) moved just past the limit in the trial
    for &k in &ends {
        let start = trace.events[..k]
            .iter()
            .rev()
            .find(|e| e.kind == EventKind::TrialStart)
            .unwrap();
        let at = |t: f64| trace.tips.iter().find(|s| s.t >= t - 1e-12).unwrap();
        let (a, b) = (at(start.t).position[3], at(trace.events[k].t).position[3]);
        let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
        assert!(d > 1.5e-3 && d < 2.0e-3, "{d}");
    }
    // the guard is replayed from the events: re-estimation reproduces the online model
    if let Ok(m) = &r {
        assert_eq!(&estimate(&trace, &p.judge(), "t").unwrap(), m);
    }
}

#[test]
fn guarded_trials_repeated_reestimate_exactly() {
    // a slowly pushed object (no balance with equal magnitudes), far from the safety stop
    for repeat in [false, true] {
        let mut h = sliding_box([0.0, 10.0, 5.0]);
        let mut p = ExploreParams::default();
        p.balance.force_min = 1.0;
        p.balance.force_max = 1.0;
        p.safety.max_object_displacement = 0.1;
        p.stage2.repeat_guarded = repeat;
        let ex = run(&mut h, &p).unwrap();
        let ev = &ex.trace.events;
        let guarded = ev
            .iter()
            .filter(|e| e.kind == EventKind::TrialEnd && e.data["reason"] == "object_moved")
            .count();
        let repeats = ev
            .iter()
            .filter(|e| e.kind == EventKind::TrialStart && e.data["repeat"] == true)
            .count();
        eprintln!("repeat {repeat}: {guarded} guarded trials, {repeats} repeats");
        assert!(guarded > 0);
        assert_eq!(repeats > 0, repeat);
        // every searched finger still has search_steps decided outcomes
        for f in ex.model.fingers.iter().filter(|f| !f.search.is_empty()) {
            assert_eq!(f.search.len(), p.stage2.search_steps, "{}", f.name);
        }
        assert_eq!(estimate(&ex.trace, &p.judge(), "t").unwrap(), ex.model);
    }
}

/// Four fingers on the faces of a box around its centre (the centre-bound forces along the normals) with a
/// cone wider than the largest probe tilt: no finger slips, in stage 1 or in a probe. The model has no mu
/// and no per-finger mu, but each probed finger's measured lower bound (`tan` 60 deg: opposite probes
/// 120 deg apart both held), below the truth; the GFO of `hx manipulate` takes the bound.
#[test]
fn unreached_cone_edge_gives_a_lower_bound_not_an_estimate() {
    let (facets, pose) = upright_box();
    let mu = 2.5; // cone 68 deg
    let mut h = PlaneHand::new(facets.clone(), mu, pose);
    let p = ExploreParams::default();
    let ex = run(&mut h, &p).unwrap();
    let m = &ex.model;
    assert_eq!(m.version, 2);
    assert_eq!(m.mu, None, "no value invented");
    let want = 60f64.to_radians().tan();
    // every finger is probed by default, the thumb too, and held under every probe
    for f in &m.fingers {
        assert!(!f.slipped_stage1 && f.probe.is_none(), "{}", f.name);
        assert_eq!(f.mu, None);
        let b = f.mu_lower_bound.expect("a bound");
        assert!((b - want).abs() < 1e-6 && b <= mu, "{} {b}", f.name);
    }
    // without the thumb probe the thumb held under one direction only: no bound
    let mut p = ExploreParams::default();
    p.probes.fingers = hx::explore::ProbeFingers::Fingers;
    let mut h2 = PlaneHand::new(facets, mu, pose);
    let m2 = run(&mut h2, &p).unwrap().model;
    assert_eq!(m2.fingers[3].mu_lower_bound, None);
    assert!(m2.fingers[0].mu_lower_bound.is_some());
    assert!((m.mu_lower_bound.unwrap() - want).abs() < 1e-6);
    assert!(m.summary().contains(">= 1.732"), "{}", m.summary());
    // the file round-trips and a version-1 file with a bound is refused
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("contact.json");
    m.save(&path).unwrap();
    assert_eq!(&ContactModel::load(&path).unwrap(), m);
    let v1 = ContactModel {
        version: 1,
        ..m.clone()
    };
    let e = v1.validate("c.json").unwrap_err().to_string();
    assert!(e.contains("mu_lower_bound"), "{e}");
    // the GFO uses the bound for every contact
    let names: Vec<String> = m.fingers.iter().map(|f| f.name.clone()).collect();
    let b = hx::grasp::GfoBounds {
        f_min: 1.0,
        f_max: 5.0,
    };
    match hx::control::GraspForces::from_model(m, "c.json", &names, b).unwrap() {
        hx::control::GraspForces::Gfo { mu: got, .. } => {
            assert!(got.iter().all(|&x| (x - want).abs() < 1e-9), "{got:?}")
        }
        _ => panic!("not the GFO"),
    }
}

/// A finger whose only slip is its probe's (every stage-2 trial held) has no measured cone edge: the sensed
/// rule leaves it unidentified with the bound of the forces it held, while the probe's angle `theta_0`,
/// which the commanded rule (the paper's) keeps, only bounds the cone from above.
#[test]
fn no_stage2_slip_gives_a_bound_not_the_probe_angle() {
    let (facets, pose) = upright_box();
    // cone 59 deg: the 60 deg probes slip, stage 2's trials (30 to 58.1 deg) all hold
    let mu = 59f64.to_radians().tan();
    let m = run(
        &mut PlaneHand::new(facets.clone(), mu, pose),
        &ExploreParams::default(),
    )
    .unwrap()
    .model;
    let fingers: Vec<_> = m.fingers.iter().filter(|f| f.name != "thumb").collect();
    for f in &fingers {
        assert!(f.probe.is_some() && !f.search.is_empty(), "{}", f.name);
        assert!(
            f.search.iter().all(|s| !s.slipped),
            "{}: {:?}",
            f.name,
            f.search
        );
        assert_eq!(f.mu, None, "{}: no value invented", f.name);
        let b = f.mu_lower_bound.expect("a bound from the held forces");
        assert!(b > 0.3 && b <= mu, "{} {b}", f.name);
    }
    assert_eq!(m.mu, None);
    assert!(m.mu_lower_bound.unwrap() <= mu);
    // the same trials under the commanded rule: the probe angle, above the truth
    let mut p = ExploreParams::default();
    p.slip.friction_rule = FrictionRule::Commanded;
    let c = run(&mut PlaneHand::new(facets, mu, pose), &p)
        .unwrap()
        .model;
    for f in c.fingers.iter().filter(|f| f.name != "thumb") {
        let got = f.mu.expect("the commanded rule's estimate");
        assert!(got > mu, "{} {got} vs {mu}", f.name);
        assert_eq!(f.mu_lower_bound, None);
    }
}

/// The plane hand with one finger's touch flag down for its first `dropped` periods (a light contact whose
/// force reading sits about the touch threshold).
struct FlickeringTouch {
    hand: PlaneHand,
    finger: usize,
    dropped: usize,
    steps: usize,
}

impl hx::hand::HandSensors for FlickeringTouch {
    fn layout(&self) -> &hx::hand::HandLayout {
        self.hand.layout()
    }
    fn observe(&self) -> hx::hand::Observation {
        let mut o = self.hand.observe();
        if self.steps < self.dropped {
            o.touch[self.finger] = false;
        }
        o
    }
    fn advance(&mut self) -> hx::Result<bool> {
        self.steps += 1;
        self.hand.advance()
    }
    fn true_contact_normals(&self) -> Option<Vec<Option<Vector3<f64>>>> {
        self.hand.true_contact_normals()
    }
    fn true_mu(&self) -> Option<f64> {
        self.hand.true_mu()
    }
}

impl hx::hand::Hand for FlickeringTouch {
    fn command(&mut self, command: &hx::hand::Command) -> hx::Result<()> {
        self.hand.command(command)
    }
}

/// A touch flag down at the start for less than `safety.touch_grace_s` is waited for (the exploration
/// starts and finishes); one down for longer stops it before any trial, naming the finger and the wait.
#[test]
fn a_touch_flag_down_at_the_start_is_waited_for_within_the_grace() {
    use hx::hand::HandSensors;
    let p = ExploreParams::default();
    let grace_periods = (p.safety.touch_grace_s / 0.002).round() as usize;
    let mut h = FlickeringTouch {
        hand: PlaneHand::tilted([0.0, 10.0, 0.0], 0.5),
        finger: 1,
        dropped: grace_periods / 2,
        steps: 0,
    };
    let ex = explore(&mut h, &p, "box", &mut |_| {}).unwrap();
    assert!(ex.model.errors.as_ref().unwrap().normal_deg[0] < 1.0);
    assert!(h.steps >= grace_periods / 2);
    let mut h = FlickeringTouch {
        hand: PlaneHand::tilted([0.0, 10.0, 0.0], 0.5),
        finger: 1,
        dropped: grace_periods * 4,
        steps: 0,
    };
    let e = explore(&mut h, &p, "box", &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("in touch at the start; middle is not (after 0.05"),
        "{e}"
    );
    assert!(h.steps <= grace_periods + 1, "{}", h.steps);
    assert!(h.observe().t <= p.safety.touch_grace_s + 0.0021);
}
