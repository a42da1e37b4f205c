//! Reading run logs (the "run log" contract of `docs/eval.md`) into [`RunData`], and evaluating a batch.

use super::metrics::{sample_previous, RunData, RunLabel};
use super::table::{build_evaluation, Evaluation, RunRecord, Skipped};
use crate::error::{Error, Result};
use crate::log::msg::{self, Fingertips, Pose};
use crate::log::{
    ChunkCache, LogFormat, LogReader, LogWriter, Message, PoseTopic, Resolution, RunChannels,
    RunInfo, Topics, RUN_METADATA,
};
use nalgebra::Vector3;
use rayon::prelude::*;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Name of the optional metadata record, written at the end of a run, that holds `outcome` and
/// `failure_reason` (it takes precedence over the same keys in `hx.run`).
pub const OUTCOME_METADATA: &str = "hx.outcome";

/// Reads one run log: metadata `hx.run` (extra keys `object`, `task`, `method`, `outcome`, optional
/// `failure_reason`; the seed from the record's `seed`), channels `/object/desired` and `/object/marker`
/// (hx.Pose) and `/hand/tips` (hx.Fingertips, `force` = sensor readings). Message times are the messages'
/// own `t` fields, sorted. The actual pose at each desired sample is the latest marker sample at or before
/// it (the first marker sample before any arrives). A failed run may lack channels (they read as empty).
pub fn read_run(path: &Path) -> Result<RunData> {
    let source = path.display().to_string();
    // The log layer checks the whole file once, keeping the decompressed chunks; the messages are then read
    // from them in one more pass (see `read_messages`), decompressing nothing again.
    let r = LogReader::open_with(path, ChunkCache::Keep)?;
    let info = r.info()?.ok_or_else(|| {
        Error::invalid(
            &source,
            format!("metadata {RUN_METADATA}"),
            "a run metadata record",
        )
    })?;
    let get = |k: &str| -> Result<String> {
        info.extra.get(k).cloned().ok_or_else(|| {
            Error::invalid(&source, format!("metadata {RUN_METADATA}.{k}"), "a value")
        })
    };
    let (object, task, method) = (get("object")?, get("task")?, get("method")?);
    if !super::metrics::METHODS.contains(&method.as_str()) {
        return Err(Error::invalid_found(
            &source,
            format!("metadata {RUN_METADATA}.method"),
            "\"exploration\" or \"baseline\"",
            format!("{method:?}"),
        ));
    }
    // The outcome is known only at the end of a run: a later `hx.outcome` record wins over `hx.run`.
    let late = r.metadata_record(OUTCOME_METADATA);
    let late_get = |k: &str| late.and_then(|m| m.get(k)).cloned();
    let outcome = match late_get("outcome") {
        Some(o) => o,
        None => get("outcome")?,
    };
    let failed = match outcome.as_str() {
        "success" => false,
        "failure" => true,
        other => {
            return Err(Error::invalid_found(
                &source,
                format!("metadata {RUN_METADATA}.outcome"),
                "\"success\" or \"failure\"",
                format!("{other:?}"),
            ))
        }
    };
    let failure_reason = late_get("failure_reason")
        .or_else(|| info.extra.get("failure_reason").cloned())
        .filter(|s| !s.is_empty());
    let (mut desired, mut marker, mut tips) = if r.is_cdr(msg::OBJECT_DESIRED) {
        read_messages_ros2(&r, failed)?
    } else {
        check_json_channels(&r, failed)?;
        read_messages(path, &r)?
    };
    sort_by_t(&source, msg::OBJECT_DESIRED, &mut desired, |p| p.t)?;
    sort_by_t(&source, msg::OBJECT_MARKER, &mut marker, |p| p.t)?;
    sort_by_t(&source, msg::TIPS, &mut tips, |m| m.t)?;
    if !failed {
        for (topic, empty) in [
            (msg::OBJECT_DESIRED, desired.is_empty()),
            (msg::OBJECT_MARKER, marker.is_empty()),
            (msg::TIPS, tips.is_empty()),
        ] {
            if empty {
                return Err(Error::invalid_found(
                    &source,
                    format!("channel {topic}"),
                    "at least one message in a successful run",
                    "none",
                ));
            }
        }
    }
    let t: Vec<f64> = desired.iter().map(|p| p.t).collect();
    let marker_t: Vec<f64> = marker.iter().map(|p| p.t).collect();
    let actual = sample_previous(&t, &marker_t)
        .into_iter()
        .map(|k| marker[k].isometry())
        .collect();
    Ok(RunData {
        label: RunLabel {
            source,
            object,
            task,
            method,
            seed: info.seed,
            failed,
            failure_reason,
        },
        desired: desired.iter().map(Pose::isometry).collect(),
        t,
        actual,
        tip_t: tips.iter().map(|m| m.t).collect(),
        tip_forces: tips
            .iter()
            .map(|m| {
                m.force
                    .iter()
                    .map(|f| Vector3::new(f[0], f[1], f[2]))
                    .collect()
            })
            .collect(),
    })
}

/// Channel checks of a version-1 (JSON) run log as `LogReader::read` does them (topic present, schema
/// name, JSON encoding); a failed run may lack channels.
fn check_json_channels(r: &LogReader, failed: bool) -> Result<()> {
    let source = r.path().display().to_string();
    for (topic, schema) in [
        (msg::OBJECT_DESIRED, <Pose as Message>::SCHEMA_NAME),
        (msg::OBJECT_MARKER, <Pose as Message>::SCHEMA_NAME),
        (msg::TIPS, <Fingertips as Message>::SCHEMA_NAME),
    ] {
        if failed && !r.has_topic(topic) {
            continue;
        }
        for c in r.require_topic(topic)? {
            if c.schema_name != schema || c.message_encoding != "json" {
                return Err(Error::invalid_found(
                    &source,
                    format!("channel {topic} schema"),
                    format!("schema {schema}, json encoding"),
                    format!("`{}`, {}", c.schema_name, c.message_encoding),
                ));
            }
        }
    }
    Ok(())
}

/// One message of a version-2 run log's contract channels.
enum RosMsg {
    Pose(usize, Pose),
    Force(usize, u64, [f64; 3]),
}

/// Reads a version-2 (ROS 2) run log's contract channels in ONE pass: `/object/desired` and
/// `/object/marker` (`geometry_msgs/msg/PoseStamped`, time = stamp) and the fingertip forces of
/// `/hand/<finger>/wrench` (`geometry_msgs/msg/WrenchStamped`, the fingers of the `hx.log` metadata; one
/// message per finger and tick, sample `k` of every finger with the same stamp).
fn read_messages_ros2(
    r: &LogReader,
    failed: bool,
) -> Result<(Vec<Pose>, Vec<Pose>, Vec<TipForces>)> {
    use crate::log::ros2::{self, PoseStamped, RosMessage, WrenchStamped};
    let source = r.path().display().to_string();
    let fingers = r.log_fingers()?;
    let wrench_topics: Vec<String> = fingers
        .iter()
        .map(|f| crate::log::wrench_topic(f))
        .collect();
    // (index, pose or not) by channel id
    let mut kinds: Vec<Option<(usize, bool)>> = Vec::new();
    let mut put = |id: u16, kind: (usize, bool)| {
        let i = usize::from(id);
        if kinds.len() <= i {
            kinds.resize(i + 1, None);
        }
        kinds[i] = Some(kind);
    };
    for (k, topic) in [msg::OBJECT_DESIRED, msg::OBJECT_MARKER].iter().enumerate() {
        if failed && !r.has_topic(topic) {
            continue;
        }
        r.check_channels(topic, PoseStamped::DEF.name, "cdr")?;
        for c in r.require_topic(topic)? {
            put(c.id, (k, true));
        }
    }
    for (k, topic) in wrench_topics.iter().enumerate() {
        if failed && !r.has_topic(topic) {
            continue;
        }
        r.check_channels(topic, WrenchStamped::DEF.name, "cdr")?;
        for c in r.require_topic(topic)? {
            put(c.id, (k, false));
        }
    }
    let ids: Vec<u16> = (0..kinds.len())
        .filter(|&i| kinds[i].is_some())
        .filter_map(|i| u16::try_from(i).ok())
        .collect();
    let msgs = r.map_messages(
        &ids,
        // The numbers straight from the CDR bytes; what that fast path does not take, serde decodes (the
        // same values, or the error naming what is wrong).
        |id, _, data| match kinds.get(usize::from(id)).copied().flatten() {
            Some((k, true)) => match ros2::decode_stamped_f64s::<7>(data) {
                Some((stamp, v)) => Ok(RosMsg::Pose(
                    k,
                    Pose {
                        t: stamp.seconds(),
                        position: [v[0], v[1], v[2]],
                        orientation: [v[3], v[4], v[5], v[6]],
                    },
                )),
                None => ros2::decode_raw::<PoseStamped>(data).map(|m| {
                    RosMsg::Pose(
                        k,
                        Pose {
                            t: m.header.stamp.seconds(),
                            position: m.pose.position.array(),
                            orientation: m.pose.quaternion(),
                        },
                    )
                }),
            },
            Some((k, false)) => match ros2::decode_stamped_f64s::<6>(data) {
                Some((stamp, v)) => Ok(RosMsg::Force(
                    k,
                    u64::try_from(stamp.nanos()).unwrap_or(0),
                    [v[0], v[1], v[2]],
                )),
                None => ros2::decode_raw::<WrenchStamped>(data).map(|m| {
                    let ns = u64::try_from(m.header.stamp.nanos()).unwrap_or(0);
                    RosMsg::Force(k, ns, m.wrench.force.array())
                }),
            },
            None => Err("a message of another channel".to_string()),
        },
        |c, k, e| {
            Error::invalid_found(
                &source,
                format!("channel {} message #{k}", c.topic),
                format!("a valid CDR {}", c.schema_name),
                e,
            )
        },
    )?;
    let (mut desired, mut marker) = (Vec::new(), Vec::new());
    let mut forces: Vec<Vec<(u64, [f64; 3])>> = vec![Vec::new(); fingers.len()];
    for (_, m) in msgs {
        match m {
            RosMsg::Pose(0, p) => desired.push(p),
            RosMsg::Pose(_, p) => marker.push(p),
            RosMsg::Force(k, ns, f) => forces[k].push((ns, f)),
        }
    }
    for (topic, poses) in [
        (msg::OBJECT_DESIRED, &desired),
        (msg::OBJECT_MARKER, &marker),
    ] {
        for (k, p) in poses.iter().enumerate() {
            if p.position
                .iter()
                .chain(&p.orientation)
                .any(|x| !x.is_finite())
            {
                return Err(Error::invalid_found(
                    &source,
                    format!("channel {topic} message #{k} pose"),
                    "finite numbers",
                    format!("{:?} {:?}", p.position, p.orientation),
                ));
            }
        }
    }
    let n = forces.first().map_or(0, Vec::len);
    let mut tips = Vec::with_capacity(n);
    for (i, f) in forces.iter().enumerate() {
        if f.len() != n {
            return Err(Error::invalid_found(
                &source,
                format!("channel {}", wrench_topics[i]),
                format!("as many messages as {} ({n})", wrench_topics[0]),
                f.len(),
            ));
        }
    }
    for k in 0..n {
        let ns = forces[0][k].0;
        let mut force = Vec::with_capacity(forces.len());
        for (i, f) in forces.iter().enumerate() {
            let (s, v) = f[k];
            if s != ns || v.iter().any(|x| !x.is_finite()) {
                return Err(Error::invalid_found(
                    &source,
                    format!("channel {} message #{k} wrench", wrench_topics[i]),
                    format!("finite forces stamped as {} message #{k}", wrench_topics[0]),
                    format!("{v:?} at {} s", s as f64 * 1e-9),
                ));
            }
            force.push(v);
        }
        tips.push(TipForces {
            t: ns as f64 * 1e-9,
            force,
        });
    }
    Ok((desired, marker, tips))
}

/// The fingertip fields the metrics need (`position` and `touch` are skipped, not parsed).
#[derive(serde::Deserialize)]
struct TipForces {
    t: f64,
    force: Vec<[f64; 3]>,
}

/// One message of the three contract channels.
enum Msg {
    Desired(Pose),
    Marker(Pose),
    Tips(TipForces),
}

/// Reads the three contract channels in ONE pass over the file (chunks in parallel, through the log layer's
/// bounded reader): `LogReader::read` would decompress the whole file once per topic.
fn read_messages(path: &Path, r: &LogReader) -> Result<(Vec<Pose>, Vec<Pose>, Vec<TipForces>)> {
    let source = path.display().to_string();
    let kinds: HashMap<u16, usize> = r
        .channels
        .iter()
        .filter_map(|c| {
            [msg::OBJECT_DESIRED, msg::OBJECT_MARKER, msg::TIPS]
                .iter()
                .position(|t| *t == c.topic)
                .map(|k| (c.id, k))
        })
        .collect();
    let ids: Vec<u16> = kinds.keys().copied().collect();
    let msgs = r.map_messages(
        &ids,
        |id, _, data| match kinds.get(&id) {
            Some(0) => serde_json::from_slice(data).map(Msg::Desired),
            Some(1) => serde_json::from_slice(data).map(Msg::Marker),
            _ => serde_json::from_slice(data).map(Msg::Tips),
        },
        |c, k, e| {
            Error::invalid_found(
                &source,
                format!("channel {} message #{k}", c.topic),
                "a message of the channel's schema",
                e,
            )
        },
    )?;
    let (mut desired, mut marker, mut tips) = (Vec::new(), Vec::new(), Vec::new());
    for (_, m) in msgs {
        match m {
            Msg::Desired(p) => desired.push(p),
            Msg::Marker(p) => marker.push(p),
            Msg::Tips(t) => tips.push(t),
        }
    }
    Ok((desired, marker, tips))
}

fn sort_by_t<T>(source: &str, topic: &str, v: &mut [T], t: impl Fn(&T) -> f64) -> Result<()> {
    if let Some(k) = v.iter().position(|m| !t(m).is_finite()) {
        return Err(Error::invalid_found(
            source,
            format!("channel {topic} message #{k} t"),
            "a finite time",
            t(&v[k]),
        ));
    }
    v.sort_by(|a, b| t(a).total_cmp(&t(b)));
    Ok(())
}

/// Reads and evaluates every log (in parallel, results in input order), touch threshold `a_f` (N).
/// `progress` is called once per finished log. A log that cannot be read or evaluated is recorded in
/// [`Evaluation::skipped`] with its error and does not stop the batch.
pub fn evaluate_logs(paths: &[PathBuf], a_f: f64, progress: &(dyn Fn() + Sync)) -> Evaluation {
    let results: Vec<Result<RunRecord>> = paths
        .par_iter()
        .map(|p| {
            let r = read_run(p).and_then(|run| RunRecord::from_run(&run, a_f));
            progress();
            r
        })
        .collect();
    let mut runs = Vec::new();
    let mut skipped = Vec::new();
    for (p, r) in paths.iter().zip(results) {
        match r {
            Ok(rec) => runs.push(rec),
            Err(e) => skipped.push(Skipped {
                source: p.display().to_string(),
                error: e.to_string(),
            }),
        }
    }
    build_evaluation(runs, skipped, a_f)
}

/// Writes `run` as a minimal run log of the contract (metadata `hx.run` with object, task, method, seed and
/// outcome; `/object/desired`, `/object/marker` at the desired sample times (the `actual` poses) and
/// `/hand/tips` with zero positions and touch flags from [`super::DEFAULT_TOUCH_THRESHOLD`]). For tests,
/// benchmarks and examples; the manipulation writes richer logs.
pub fn write_run_log(path: &Path, run: &RunData) -> Result<()> {
    write_run_log_in(path, run, LogFormat::Ros2)
}

/// [`write_run_log`] in a given log format (version 1, JSON, for compatibility tests).
pub fn write_run_log_in(path: &Path, run: &RunData, format: LogFormat) -> Result<()> {
    let mut info = RunInfo::new("hx eval write_run_log");
    let l = &run.label;
    info.seed = l.seed;
    for (k, v) in [
        ("object", l.object.as_str()),
        ("task", l.task.as_str()),
        ("method", l.method.as_str()),
        ("outcome", if l.failed { "failure" } else { "success" }),
    ] {
        info.extra.insert(k.to_string(), v.to_string());
    }
    if let Some(r) = &l.failure_reason {
        info.extra.insert("failure_reason".to_string(), r.clone());
    }
    let mut w = LogWriter::create_in(path, &info, 0, format)?;
    let n = run.tip_forces.first().map_or(0, Vec::len);
    let fingers: Vec<String> = (0..n).map(|i| format!("finger{i}")).collect();
    let topics = Topics {
        joints: false,
        command: false,
        poses: [true, false, true, false],
        events: false,
        tf: false,
        ..Topics::default()
    };
    let mut ch = RunChannels::new(&mut w, &fingers, topics, Resolution::Exact)?;
    for (k, &t) in run.t.iter().enumerate() {
        ch.pose_at(&mut w, PoseTopic::Desired, t, &run.desired[k])?;
        if let Some(a) = run.actual.get(k) {
            ch.pose_at(&mut w, PoseTopic::Marker, t, a)?;
        }
    }
    for (k, &t) in run.tip_t.iter().enumerate() {
        let f = &run.tip_forces[k];
        let m = Fingertips {
            t,
            position: vec![[0.0; 3]; f.len()],
            force: f.iter().map(|v| [v.x, v.y, v.z]).collect(),
            touch: f
                .iter()
                .map(|v| super::metrics::in_touch(v, super::DEFAULT_TOUCH_THRESHOLD))
                .collect(),
        };
        ch.tips(&mut w, &m)?;
    }
    w.finish()
}
