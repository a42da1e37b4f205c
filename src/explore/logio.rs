//! The exploration log (MCAP via [`crate::log`]): writing a [`Trace`] and reading one back for offline
//! re-estimation.

use super::estimate::{reestimate_trace, ReestimateParams};
use super::model::ContactModel;
use super::trace::*;
use crate::error::{Error, Result};
use crate::log::{msg, LogReader, LogWriter, RunInfo};
use std::path::Path;

const TOPIC_TIPS: &str = msg::TIPS;
const TOPIC_COMMAND: &str = msg::COMMAND;
const TOPIC_MARKER: &str = msg::OBJECT_MARKER;
const TOPIC_EVENTS: &str = msg::EVENTS;

enum Item<'a> {
    Tips(&'a TipSample),
    Command(&'a CommandSample),
    Marker(&'a MarkerSample),
    Event(&'a EventRecord),
}

/// Writes `trace` as an MCAP log at `path` (atomically: a temporary file renamed into place).
pub fn write_log(path: &Path, trace: &Trace, info: &RunInfo) -> Result<()> {
    let mut w = LogWriter::create(path, info)?;
    let tips = w.channel::<msg::Fingertips>(TOPIC_TIPS)?;
    let cmd = w.channel::<msg::TipCommand>(TOPIC_COMMAND)?;
    let marker = w.channel::<msg::Pose>(TOPIC_MARKER)?;
    let ev = w.channel::<msg::Event>(TOPIC_EVENTS)?;
    let mut items: Vec<(f64, Item)> = Vec::new();
    items.extend(trace.tips.iter().map(|s| (s.t, Item::Tips(s))));
    items.extend(trace.commands.iter().map(|s| (s.t, Item::Command(s))));
    items.extend(trace.markers.iter().map(|s| (s.t, Item::Marker(s))));
    items.extend(trace.events.iter().map(|s| (s.t, Item::Event(s))));
    // stable: the order within a topic is kept
    items.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (t, it) in items {
        match it {
            Item::Tips(s) => w.write(
                tips,
                t,
                &msg::Fingertips {
                    t,
                    position: s.position.clone(),
                    force: s.force.clone(),
                    touch: s.touch.clone(),
                },
            )?,
            Item::Command(s) => w.write(
                cmd,
                t,
                &msg::TipCommand {
                    t,
                    force: s.force.clone(),
                    status: s.status.clone(),
                    solve_time_s: 0.0,
                },
            )?,
            Item::Marker(s) => w.write(
                marker,
                t,
                &msg::Pose {
                    t,
                    position: s.position,
                    orientation: s.orientation,
                },
            )?,
            Item::Event(s) => w.write(
                ev,
                t,
                &msg::Event {
                    t,
                    stage: s.stage.clone(),
                    kind: s.kind.clone(),
                    finger: s.finger,
                    data: s.data.clone(),
                },
            )?,
        }
    }
    w.finish()
}

/// Reads the exploration channels of a log: `/hand/tips` and `/events` are required, `/hand/command`
/// and `/object/marker` optional.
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
    let tips = r
        .read::<msg::Fingertips>(TOPIC_TIPS)?
        .into_iter()
        .map(|(_, m)| TipSample {
            t: m.t,
            position: m.position,
            force: m.force,
            touch: m.touch,
        })
        .collect();
    let events = r
        .read::<msg::Event>(TOPIC_EVENTS)?
        .into_iter()
        .map(|(_, m)| EventRecord {
            t: m.t,
            stage: m.stage,
            kind: m.kind,
            finger: m.finger,
            data: m.data,
        })
        .collect();
    let commands = if r.has_topic(TOPIC_COMMAND) {
        r.read::<msg::TipCommand>(TOPIC_COMMAND)?
            .into_iter()
            .map(|(_, m)| CommandSample {
                t: m.t,
                force: m.force,
                status: m.status,
            })
            .collect()
    } else {
        vec![]
    };
    let markers = if r.has_topic(TOPIC_MARKER) {
        r.read::<msg::Pose>(TOPIC_MARKER)?
            .into_iter()
            .map(|(_, m)| MarkerSample {
                t: m.t,
                position: m.position,
                orientation: m.orientation,
            })
            .collect()
    } else {
        vec![]
    };
    Ok(Trace {
        tips,
        commands,
        markers,
        events,
    })
}

/// Offline re-estimation: recomputes the contact model from a recorded exploration log, with the
/// recorded parameters unless `params` overrides them (see [`reestimate_trace`]). Bad or foreign logs
/// (missing channels, wrong finger count, no exploration events) are errors naming the file (exit 2).
pub fn reestimate(log: &Path, params: &ReestimateParams) -> Result<ContactModel> {
    let trace = read_log(log)?;
    reestimate_trace(&trace, params, &log.display().to_string())
}
