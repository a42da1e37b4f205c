//! One benchmark case (object x seed) on the simulated hand, and all of a shard's cases in parallel.
//!
//! A case: [`crate::sim::explore_simulated`] with the default exploration parameters; then task 2 through
//! [`crate::sim::run_simulated`] (what `hx manipulate` runs) with the method, when the exploration gave a
//! contact model, and with the baseline; the run logs go to a temporary folder and are evaluated there by
//! [`crate::eval`] (e_pos, e_rot, contact loss), then removed. Every case depends only on its object, seed and
//! the settings, so the results do not depend on the number of threads or the order cases finish in.

use super::report::{
    BenchmarkFile, Case, Exploration, FingerResult, Manipulation, Settings, SuiteInfo,
    SuiteObjectInfo,
};
use super::suite::{Shard, Suite, SuiteObject};
use crate::control::{weight_wrench, ManipulateParams, Method, DEFAULT_VSF_SQUEEZE_PER_WEIGHT};
use crate::error::{Error, Result};
use crate::eval::{read_run, RunRecord, DEFAULT_TOUCH_THRESHOLD};
use crate::explore::{ContactModel, ExploreParams};
use crate::grasp::{Contact, GfoBounds, GfoSolver, GfoStatus};
use crate::sim::scene::load_object;
use crate::sim::{
    explore_simulated, run_simulated, Fidelity, ObjectVariation, SimExploreOptions, SimulatedRun,
};
use nalgebra::Vector3;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// GFO force bounds of the method's runs (N): `hx manipulate`'s defaults.
pub const GFO_BOUNDS: GfoBounds = crate::control::DEFAULT_GFO_BOUNDS;
/// Lift height of the runs (m): `hx manipulate`'s default.
pub const LIFT_HEIGHT: f64 = 0.05;

/// What a benchmark runs.
pub struct BenchmarkOptions {
    /// The objects.
    pub suite: Suite,
    /// The seeds each object is explored and manipulated with.
    pub seeds: Vec<u64>,
    /// Which cases this run takes.
    pub shard: Shard,
    /// The learned task 2 (a DMP model file).
    pub dmp: PathBuf,
    /// How the DMP is named in the results (`demos/task2.mcap (embedded)` or the file given).
    pub dmp_source: String,
    /// Simulator fidelity of the explorations and runs.
    pub fidelity: Fidelity,
    /// Which point of each fingertip the simulated hand reports, in the explorations and runs.
    pub tip_position: crate::sim::TipPosition,
    /// Task duration (s); `None`: the demonstration's.
    pub duration: Option<f64>,
    /// Exploration parameters.
    pub explore: ExploreParams,
    /// The name of the exploration parameters in the results (`default`).
    pub explore_name: String,
}

/// One finished case, for progress reports.
pub struct CaseProgress<'a> {
    /// Cases finished so far in this run (1-based).
    pub done: usize,
    /// Cases of this run.
    pub total: usize,
    /// The case.
    pub case: &'a Case,
}

/// Runs the shard's cases in parallel (rayon, all cores) and returns the results in case order;
/// `progress` is called from the worker threads as each case finishes.
pub fn run_benchmark(
    opts: &BenchmarkOptions,
    progress: &(dyn Fn(&CaseProgress) + Sync),
) -> Result<BenchmarkFile> {
    let start = std::time::Instant::now();
    let (model, _, _) = crate::dmp::ModelFile::read(&opts.dmp)?;
    let duration = opts.duration.unwrap_or(model.duration);
    if !(duration.is_finite() && (0.0..=600.0).contains(&duration)) {
        return Err(Error::invalid_found(
            "command line",
            "--duration",
            "a task duration in [0, 600] s",
            duration,
        ));
    }
    let settings = Settings {
        task: "task2".into(),
        dmp: opts.dmp_source.clone(),
        task_duration_s: duration,
        fidelity: opts.fidelity.as_str().to_string(),
        tip_position: opts.tip_position.as_str().to_string(),
        explore: opts.explore_name.clone(),
        gfo_f_min_n: GFO_BOUNDS.f_min,
        gfo_f_max_n: GFO_BOUNDS.f_max,
        vsf_squeeze_per_weight: DEFAULT_VSF_SQUEEZE_PER_WEIGHT,
        lift_height_m: LIFT_HEIGHT,
        touch_threshold_n: DEFAULT_TOUCH_THRESHOLD,
    };
    let n_seeds = opts.seeds.len();
    let total = opts.suite.objects.len() * n_seeds;
    let ks: Vec<usize> = (0..total).filter(|&k| opts.shard.has(k)).collect();
    let done = AtomicUsize::new(0);
    let cases: Vec<Case> = ks
        .par_iter()
        .map(|&k| {
            let object = &opts.suite.objects[k / n_seeds];
            let seed = opts.seeds[k % n_seeds];
            let case = run_case(k, object, seed, opts, duration);
            let d = done.fetch_add(1, Ordering::SeqCst) + 1;
            if let Ok(c) = &case {
                progress(&CaseProgress {
                    done: d,
                    total: ks.len(),
                    case: c,
                });
            }
            case
        })
        .collect::<Result<Vec<Case>>>()?;
    let suite = SuiteInfo {
        source: opts.suite.source.clone(),
        objects: opts
            .suite
            .objects
            .iter()
            .map(|o| SuiteObjectInfo {
                name: o.name.clone(),
                family: o.family.clone(),
                mu: o.mu,
            })
            .collect(),
        seeds: opts.seeds.clone(),
    };
    let shard = (opts.shard != Shard::ALL).then_some(opts.shard);
    Ok(BenchmarkFile::new(
        suite,
        settings,
        shard,
        cases,
        start.elapsed().as_secs_f64(),
    ))
}

/// One case. Errors only for what is not the case's outcome (a temporary folder that cannot be made); a
/// failed pre-grasp, a stopped exploration or a lost object are results.
fn run_case(
    index: usize,
    object: &SuiteObject,
    seed: u64,
    opts: &BenchmarkOptions,
    duration: f64,
) -> Result<Case> {
    let tmp = tempfile::Builder::new()
        .prefix("hx-benchmark-case-")
        .tempdir()
        .map_err(|e| Error::io(std::env::temp_dir(), e))?;
    let path = object.path.to_string_lossy().into_owned();
    let spec = load_object(&path, seed, ObjectVariation::Seeded)?;
    let true_mu = spec.mu;
    let explore_opts = SimExploreOptions {
        object: path.clone(),
        fidelity: opts.fidelity,
        tip_contact: crate::sim::TipContactModel::Point,
        tip_position: opts.tip_position,
        seed,
        params: opts.explore.clone(),
        log: None,
        command_line: format!("hx benchmark (exploration of {} seed {seed})", object.name),
    };
    let (exploration, model) = match explore_simulated(&explore_opts, &mut |_| {}) {
        Err(e) => (Exploration::stopped(format!("setup failed: {e}")), None),
        Ok(out) => match out.model {
            Err(e) => (Exploration::stopped(e.to_string()), None),
            Ok(m) => {
                let mut e = exploration_of(&m, true_mu);
                e.holdable = out
                    .gravity_palm
                    .and_then(|g| holdable_of(&m, spec.mass, &g));
                (e, Some(m))
            }
        },
    };
    let run = |method: Method, log: &Path| -> Manipulation {
        let params = ManipulateParams {
            duration,
            lift_height: LIFT_HEIGHT,
            ..Default::default()
        };
        let r = SimulatedRun {
            dmp: opts.dmp.clone(),
            task: Some("task2".into()),
            object: path.clone(),
            method,
            seed,
            fidelity: opts.fidelity,
            tip_contact: crate::sim::TipContactModel::Point,
            tip_position: opts.tip_position,
            bounds: GFO_BOUNDS,
            vsf_squeeze_per_weight: DEFAULT_VSF_SQUEEZE_PER_WEIGHT,
            params,
            output: log.to_path_buf(),
            log_format: crate::log::LogFormat::Ros2,
            command: format!("hx benchmark (task2 on {} seed {seed})", object.name),
        };
        match run_simulated(&r) {
            Err(e) => Manipulation::failed(format!("run not started: {e}")),
            Ok(o) => {
                let metrics = read_run(log)
                    .and_then(|d| RunRecord::from_run(&d, DEFAULT_TOUCH_THRESHOLD))
                    .map(|r| r.metrics);
                match (o.failed, metrics) {
                    (true, _) => Manipulation::failed(o.reason.unwrap_or_default()),
                    (false, Ok(Some(m))) => Manipulation::success(m.e_pos, m.e_rot, m.contact_loss),
                    (false, Ok(None)) => Manipulation::failed("run log without metrics".into()),
                    (false, Err(e)) => Manipulation::failed(format!("run log unreadable: {e}")),
                }
            }
        }
    };
    let method = match &model {
        Some(m) => {
            let contact = tmp.path().join("contact.json");
            m.save(&contact)?;
            run(
                Method::Exploration(contact),
                &tmp.path().join("method.mcap"),
            )
        }
        None => Manipulation::not_run(),
    };
    let baseline = run(Method::Baseline, &tmp.path().join("baseline.mcap"));
    Ok(Case {
        index,
        object: object.name.clone(),
        family: object.family.clone(),
        seed,
        true_mu,
        exploration,
        method,
        baseline,
    })
}

/// Whether the explored grasp holds the object at rest under the truth ([`Exploration::holdable`]): the
/// model's initial contacts and true normals into [`holds_at_rest`] with the true mu.
fn holdable_of(m: &ContactModel, mass: f64, gravity: &Vector3<f64>) -> Option<bool> {
    let truth = m.ground_truth.as_ref()?;
    if truth.normals.len() != m.fingers.len() {
        return None;
    }
    let origin = Vector3::from(m.object_frame.position);
    let contacts: Vec<Contact> = m
        .fingers
        .iter()
        .zip(&truth.normals)
        .map(|(f, n)| {
            Contact::new(
                Vector3::from(f.contact_palm) - origin,
                Vector3::from(*n),
                truth.mu,
            )
        })
        .collect();
    holds_at_rest(&contacts, mass, gravity)
}

/// The force bounds of [`holds_at_rest`]: any normal force from zero (the method's lower bound is a squeeze it
/// chooses, not physics) up to the method's upper bound.
const HOLD_BOUNDS: GfoBounds = GfoBounds {
    f_min: 0.0,
    f_max: GFO_BOUNDS.f_max,
};

/// Whether point contacts can hold an object of `mass` at rest: eq. 7 with [`HOLD_BOUNDS`] and the method's
/// load (the weight, `gravity` in the contacts' frame, at their origin, as `hx manipulate` loads its GFO) is
/// feasible. `None` when the solver ends without a solution or a certificate of infeasibility.
fn holds_at_rest(contacts: &[Contact], mass: f64, gravity: &Vector3<f64>) -> Option<bool> {
    let mut solver = GfoSolver::new(contacts.len()).ok()?;
    let r = solver
        .solve(contacts, &HOLD_BOUNDS, &weight_wrench(mass, gravity))
        .ok()?;
    match r.status {
        GfoStatus::Solved => Some(true),
        GfoStatus::Infeasible => Some(false),
        GfoStatus::Failed => None,
    }
}

/// The results of a finished exploration: per finger, the normal error against the simulator's true normal
/// at the initial contact, and the friction estimate, or `unidentified` where the finger has none.
fn exploration_of(m: &ContactModel, true_mu: f64) -> Exploration {
    let truth = m.ground_truth.as_ref();
    let fingers = m
        .fingers
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let normal_error_rad = truth.and_then(|t| t.normals.get(i)).map(|n| {
                let a = nalgebra::Vector3::from(f.normal);
                let b = nalgebra::Vector3::from(*n);
                a.angle(&b)
            });
            FingerResult {
                name: f.name.clone(),
                thumb: i == m.hand.thumb,
                normal_error_rad,
                mu: f.mu,
                mu_lower_bound: f.mu_lower_bound.filter(|_| f.mu.is_none()),
                mu_status: match (f.mu, f.mu_lower_bound) {
                    (Some(_), _) => "identified",
                    (None, Some(_)) => "lower_bound",
                    (None, None) => "unidentified",
                }
                .into(),
                mu_error: f.mu.map(|mu| mu - true_mu),
            }
        })
        .collect();
    Exploration {
        finished: true,
        stop_reason: None,
        fingers,
        mu: m.mu,
        trials: Some(m.trials),
        sim_time_s: Some(m.duration.total_s),
        holdable: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 0.1 kg object pinched by two opposite contacts 3 cm from its centre, gravity across the pinch axis:
    /// held where friction carries the weight, not where the cones are too narrow or the faces lean out.
    #[test]
    fn a_pinch_holds_where_friction_carries_the_weight() {
        let g = Vector3::new(0.0, 0.0, -9.81);
        let pinch = |mu: f64, lean_deg: f64| {
            // the faces' inward normals tilted `lean_deg` downward (the object narrows toward its top)
            let (s, c) = lean_deg.to_radians().sin_cos();
            [
                Contact::new(Vector3::new(0.03, 0.0, 0.0), Vector3::new(-c, 0.0, -s), mu),
                Contact::new(Vector3::new(-0.03, 0.0, 0.0), Vector3::new(c, 0.0, -s), mu),
            ]
        };
        assert_eq!(holds_at_rest(&pinch(0.5, 0.0), 0.1, &g), Some(true));
        // two forces of at most 10 N carry 0.98 N only with mu >= 0.049
        assert_eq!(holds_at_rest(&pinch(0.06, 0.0), 0.1, &g), Some(true));
        assert_eq!(holds_at_rest(&pinch(0.04, 0.0), 0.1, &g), Some(false));
        // three fingers against a thumb whose normal is 30 deg off theirs: the method's 3 N on every finger
        // needs more than 10 N of the thumb, but the grasp holds with less squeeze
        let (s30, c30) = 30f64.to_radians().sin_cos();
        let mut four = vec![
            Contact::new(
                Vector3::new(0.03, 0.02, 0.0),
                Vector3::new(-1.0, 0.0, 0.0),
                0.5,
            ),
            Contact::new(
                Vector3::new(0.03, 0.0, 0.0),
                Vector3::new(-1.0, 0.0, 0.0),
                0.5,
            ),
            Contact::new(
                Vector3::new(0.03, -0.02, 0.0),
                Vector3::new(-1.0, 0.0, 0.0),
                0.5,
            ),
            Contact::new(
                Vector3::new(-0.03, 0.0, 0.0),
                Vector3::new(c30, s30, 0.0),
                0.5,
            ),
        ];
        let mut solver = GfoSolver::new(4).unwrap();
        let w = weight_wrench(0.1, &g);
        assert_eq!(
            solver.solve(&four, &GFO_BOUNDS, &w).unwrap().status,
            GfoStatus::Infeasible
        );
        assert_eq!(holds_at_rest(&four, 0.1, &g), Some(true));
        four[3].n = Vector3::new(1.0, 0.0, 0.0);
        assert_eq!(holds_at_rest(&four, 0.1, &g), Some(true));
        // faces leaning 30 deg, beyond the 26.6 deg cone of mu 0.5: every force pushes the object down
        assert_eq!(holds_at_rest(&pinch(0.5, 30.0), 0.1, &g), Some(false));
        assert_eq!(holds_at_rest(&pinch(0.5, 20.0), 0.1, &g), Some(true));
    }
}
