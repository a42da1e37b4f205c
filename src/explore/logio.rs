//! The exploration log (MCAP via [`crate::log`]): writing a [`Trace`] and reading one back for offline
//! re-estimation.

use super::estimate::{reestimate_trace, ReestimateParams};
use super::model::ContactModel;
use super::trace::{Event, Fingertips, Pose, TipCommand, Trace};
use crate::error::{Error, Result};
use crate::log::scene::SceneTick;
use crate::log::{
    frames, msg, to_nanos, LogFormat, LogReader, LogWriter, PoseTopic, Resolution, RunChannels,
    RunInfo, Topics,
};
use nalgebra::{Point3, Vector3};
use std::collections::HashMap;
use std::path::Path;

const TOPIC_TIPS: &str = msg::TIPS;
const TOPIC_COMMAND: &str = msg::COMMAND;
const TOPIC_MARKER: &str = msg::OBJECT_MARKER;
const TOPIC_EVENTS: &str = msg::EVENTS;

enum Item<'a> {
    Tips(&'a Fingertips),
    Command(&'a TipCommand),
    Marker(&'a Pose),
    Event(&'a Event),
}

/// The finger names of a trace: those of its exploration start event (`data.fingers`), else `finger0`,
/// `finger1`, ... for the fingers of its first tips sample.
fn finger_names(trace: &Trace) -> Vec<String> {
    let from_start = trace.events.iter().find_map(|e| {
        let names = e.data.get("fingers")?.as_array()?;
        names
            .iter()
            .map(|n| n.as_str().map(str::to_string))
            .collect::<Option<Vec<String>>>()
    });
    from_start.unwrap_or_else(|| {
        let n = trace.tips.first().map_or(0, |s| s.position.len());
        (0..n).map(|i| format!("finger{i}")).collect()
    })
}

/// Writes `trace` as an MCAP log at `path` (atomically: a temporary file renamed into place), its records in
/// time order (stable: the order within a topic is kept): `/hand/tips` with `/hand/<finger>/wrench`,
/// `/hand/command`, `/object/marker` and `/events`, values exactly as in the trace.
pub fn write_log(path: &Path, trace: &Trace, info: &RunInfo) -> Result<()> {
    write_log_in(path, trace, info, LogFormat::Ros2)
}

/// [`write_log`] in a given log format (version 1, JSON, for compatibility tests).
pub fn write_log_in(path: &Path, trace: &Trace, info: &RunInfo, format: LogFormat) -> Result<()> {
    let mut w = LogWriter::create_in(path, info, 0, format)?;
    let topics = Topics {
        joints: false,
        poses: [true, false, false, false],
        tf: false,
        ..Topics::default()
    };
    let mut ch = RunChannels::new(&mut w, &finger_names(trace), topics, Resolution::Exact)?;
    let mut items: Vec<(f64, Item)> = Vec::new();
    items.extend(trace.tips.iter().map(|s| (s.t, Item::Tips(s))));
    items.extend(trace.commands.iter().map(|s| (s.t, Item::Command(s))));
    items.extend(trace.markers.iter().map(|s| (s.t, Item::Marker(s))));
    items.extend(trace.events.iter().map(|s| (s.t, Item::Event(s))));
    items.sort_by(|a, b| a.0.total_cmp(&b.0));
    // the scene at the display rate: the first tips sample of each 1/TF_RATE period, with the last command
    let mut last_command: Option<&TipCommand> = None;
    let mut last_period: Option<i64> = None;
    for (_, it) in items {
        match it {
            Item::Tips(s) => {
                ch.tips(&mut w, s)?;
                let period = (s.t * frames::TF_RATE).floor() as i64;
                if last_period != Some(period) {
                    last_period = Some(period);
                    ch.display_tick(&mut w, None, &scene_tick(s, last_command))?;
                }
            }
            Item::Command(s) => {
                ch.command(&mut w, s)?;
                last_command = Some(s);
            }
            Item::Marker(s) => ch.pose(&mut w, PoseTopic::Marker, s)?,
            Item::Event(s) => ch.event(&mut w, s)?,
        }
    }
    w.finish()
}

/// The scene of a tips sample (contacts, measured and commanded forces; the trace carries no cones).
fn scene_tick(s: &Fingertips, command: Option<&TipCommand>) -> SceneTick {
    let v = |f: &[f64; 3]| Vector3::new(f[0], f[1], f[2]);
    SceneTick {
        t: s.t,
        contacts: s
            .position
            .iter()
            .map(|p| Point3::new(p[0], p[1], p[2]))
            .collect(),
        touch: s.touch.clone(),
        measured: s.force.iter().map(v).collect(),
        commanded: command
            .map(|c| c.force.iter().map(v).collect())
            .unwrap_or_default(),
        true_cones: Vec::new(),
        estimated_cones: Vec::new(),
    }
}

/// Reads the exploration channels of a log (version 2, ROS 2, or version 1, JSON): `/hand/tips` and
/// `/events` are required, `/hand/command` and `/object/marker` optional. In a version-2 log the times are
/// the `t` fields of the hx_msgs messages; a marker pose takes the exact time of the tips sample of its
/// stamp (its stamp is that time in whole nanoseconds), so the trace reads back exactly as it was written.
pub fn read_log(path: &Path) -> Result<Trace> {
    let r = LogReader::open(path)?;
    for topic in [TOPIC_TIPS, TOPIC_EVENTS] {
        if !r.has_topic(topic) {
            return Err(Error::mcap(
                path,
                format!("no `{topic}` channel: not an exploration log (see docs/explore.md)"),
            ));
        }
    }
    fn records<M: crate::log::Message>(r: &LogReader, topic: &str) -> Result<Vec<M>> {
        Ok(r.read::<M>(topic)?.into_iter().map(|(_, m)| m).collect())
    }
    let optional = |topic: &str| r.has_topic(topic);
    let tips: Vec<Fingertips> = records(&r, TOPIC_TIPS)?;
    let mut markers: Vec<Pose> = if optional(TOPIC_MARKER) {
        records(&r, TOPIC_MARKER)?
    } else {
        vec![]
    };
    if r.is_cdr(TOPIC_MARKER) {
        let exact: HashMap<u64, f64> = tips.iter().map(|s| (to_nanos(s.t), s.t)).collect();
        for m in &mut markers {
            if let Some(t) = exact.get(&to_nanos(m.t)) {
                m.t = *t;
            }
        }
    }
    Ok(Trace {
        tips,
        commands: if optional(TOPIC_COMMAND) {
            records(&r, TOPIC_COMMAND)?
        } else {
            vec![]
        },
        markers,
        events: records(&r, TOPIC_EVENTS)?,
    })
}

/// Offline re-estimation: recomputes the contact model from a recorded exploration log, with the
/// recorded parameters unless `params` overrides them (see [`reestimate_trace`]). Bad or foreign logs
/// (missing channels, wrong finger count, no exploration events) are errors naming the file (exit 2).
pub fn reestimate(log: &Path, params: &ReestimateParams) -> Result<ContactModel> {
    let trace = read_log(log)?;
    reestimate_trace(&trace, params, &log.display().to_string())
}
