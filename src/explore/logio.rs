//! The exploration log (MCAP via [`crate::log`]): writing a [`Trace`] and reading one back for offline
//! re-estimation.

use super::estimate::{reestimate_trace, ReestimateParams};
use super::model::ContactModel;
use super::trace::{Event, Fingertips, Pose, TipCommand, Trace};
use crate::error::{Error, Result};
use crate::log::{msg, LogReader, LogWriter, RunInfo};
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

/// Writes `trace` as an MCAP log at `path` (atomically: a temporary file renamed into place), its records in
/// time order (stable: the order within a topic is kept).
pub fn write_log(path: &Path, trace: &Trace, info: &RunInfo) -> Result<()> {
    let mut w = LogWriter::create(path, info)?;
    let tips = w.channel::<Fingertips>(TOPIC_TIPS)?;
    let cmd = w.channel::<TipCommand>(TOPIC_COMMAND)?;
    let marker = w.channel::<Pose>(TOPIC_MARKER)?;
    let ev = w.channel::<Event>(TOPIC_EVENTS)?;
    let mut items: Vec<(f64, Item)> = Vec::new();
    items.extend(trace.tips.iter().map(|s| (s.t, Item::Tips(s))));
    items.extend(trace.commands.iter().map(|s| (s.t, Item::Command(s))));
    items.extend(trace.markers.iter().map(|s| (s.t, Item::Marker(s))));
    items.extend(trace.events.iter().map(|s| (s.t, Item::Event(s))));
    items.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (t, it) in items {
        match it {
            Item::Tips(s) => w.write(tips, t, s)?,
            Item::Command(s) => w.write(cmd, t, s)?,
            Item::Marker(s) => w.write(marker, t, s)?,
            Item::Event(s) => w.write(ev, t, s)?,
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
    fn records<M: crate::log::Message>(r: &LogReader, topic: &str) -> Result<Vec<M>> {
        Ok(r.read::<M>(topic)?.into_iter().map(|(_, m)| m).collect())
    }
    let optional = |topic: &str| r.has_topic(topic);
    Ok(Trace {
        tips: records(&r, TOPIC_TIPS)?,
        commands: if optional(TOPIC_COMMAND) {
            records(&r, TOPIC_COMMAND)?
        } else {
            vec![]
        },
        markers: if optional(TOPIC_MARKER) {
            records(&r, TOPIC_MARKER)?
        } else {
            vec![]
        },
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
