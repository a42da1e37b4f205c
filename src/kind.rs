//! Which kind of hx file a file is, recognised by its distinctive fields, so that a reader given a file of
//! another kind says so ("this is a contact model, not a DMP model") instead of reporting a missing field.

use serde_json::Value;

/// The kinds of file hx reads and writes, each named as errors name it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    /// `*.dmp.json` from `hx learn`.
    DmpModel,
    /// `contact.json` from `hx explore`.
    ContactModel,
    /// An object file (`data/objects/*.json`, `hx objects generate`).
    Object,
    /// A mesh object's sidecar (`*.object.json`).
    MeshSidecar,
    /// An exploration params file (`hx.explore_params`).
    ExploreParams,
    /// The setup table (`hx.setup`).
    Setup,
    /// A task file (`data/tasks/*.json`).
    Task,
    /// A trajectory from `hx reproduce` (`hx.trajectory`).
    Trajectory,
    /// A GFO problem (`hx gfo`).
    GfoProblem,
    /// A hand config (`*.hand.json`).
    HandConfig,
    /// `benchmark.json` from `hx benchmark`.
    BenchmarkResult,
    /// `table1.json` from `hx evaluate`.
    Table1,
    /// An MCAP log.
    Log,
}

impl FileKind {
    /// The kind with its article, as errors say it: `a DMP model (hx learn)`.
    pub fn described(self) -> &'static str {
        match self {
            FileKind::DmpModel => "a DMP model (from hx learn)",
            FileKind::ContactModel => "a contact model (from hx explore)",
            FileKind::Object => "an object file",
            FileKind::MeshSidecar => "a mesh object's sidecar (*.object.json)",
            FileKind::ExploreParams => "an exploration params file (hx.explore_params)",
            FileKind::Setup => "a setup table (hx.setup)",
            FileKind::Task => "a task file",
            FileKind::Trajectory => "a trajectory (from hx reproduce)",
            FileKind::GfoProblem => "a GFO problem",
            FileKind::HandConfig => "a hand config",
            FileKind::BenchmarkResult => "a benchmark results file (benchmark.json)",
            FileKind::Table1 => "a Table I results file (table1.json from hx evaluate)",
            FileKind::Log => "an MCAP log",
        }
    }
}

/// The kind of hx file a JSON value is, when its fields say so.
pub fn identify(v: &Value) -> Option<FileKind> {
    let o = v.as_object()?;
    let has = |k: &str| o.contains_key(k);
    if let Some(kind) = o.get("kind").and_then(Value::as_str) {
        return match kind {
            "hx.dmp" => Some(FileKind::DmpModel),
            "hx.explore_params" => Some(FileKind::ExploreParams),
            "hx.setup" => Some(FileKind::Setup),
            "hx.trajectory" => Some(FileKind::Trajectory),
            "hx.table1" => Some(FileKind::Table1),
            _ => None,
        };
    }
    if has("object_frame") && has("fingers") && has("hand") {
        Some(FileKind::ContactModel)
    } else if has("parts") && has("mass") {
        Some(FileKind::Object)
    } else if has("keyframes") {
        Some(FileKind::Task)
    } else if has("contacts") && has("wrench") {
        Some(FileKind::GfoProblem)
    } else if has("urdf") && has("tip_radius") {
        Some(FileKind::HandConfig)
    } else if has("suite") && has("cases") && has("summary") {
        Some(FileKind::BenchmarkResult)
    } else if has("scale") && has("mass") && has("mu") {
        Some(FileKind::MeshSidecar)
    } else {
        None
    }
}

/// The kind of hx file `bytes` are: an MCAP log by its magic, else a JSON file by its fields.
pub fn identify_bytes(bytes: &[u8]) -> Option<FileKind> {
    if bytes.starts_with(b"\x89MCAP") {
        return Some(FileKind::Log);
    }
    identify(&serde_json::from_slice::<Value>(bytes).ok()?)
}

/// "this is X, not Y" when `bytes` are recognisably another kind of hx file than `expected`.
pub fn mismatch(bytes: &[u8], expected: FileKind) -> Option<String> {
    match identify_bytes(bytes) {
        Some(k) if k != expected => Some(format!(
            "this is {}, not {}",
            k.described(),
            expected.described()
        )),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_files_are_recognised() {
        let cases: [(&str, FileKind); 6] = [
            (include_str!("../data/objects/obj1.json"), FileKind::Object),
            (include_str!("../data/tasks/task1.json"), FileKind::Task),
            (include_str!("../data/gfo/box4.json"), FileKind::GfoProblem),
            (
                include_str!("../data/explore-hx.json"),
                FileKind::ExploreParams,
            ),
            (include_str!("../data/setup.json"), FileKind::Setup),
            (
                include_str!("../data/hands/allegro_right.hand.json"),
                FileKind::HandConfig,
            ),
        ];
        for (text, kind) in cases {
            assert_eq!(identify_bytes(text.as_bytes()), Some(kind));
        }
        assert_eq!(
            identify_bytes(include_bytes!("../demos/task1.mcap")),
            Some(FileKind::Log)
        );
        assert_eq!(identify_bytes(b"{\"a\": 1}"), None);
        assert_eq!(identify_bytes(b"not json"), None);
    }

    #[test]
    fn mismatch_names_both_kinds_and_not_the_same_kind() {
        let task = include_bytes!("../data/tasks/task1.json");
        let m = mismatch(task, FileKind::DmpModel).unwrap();
        assert_eq!(m, "this is a task file, not a DMP model (from hx learn)");
        assert_eq!(mismatch(task, FileKind::Task), None);
    }
}
