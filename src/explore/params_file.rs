//! The exploration params file (`kind` `hx.explore_params`, version 1; docs/formats.md): the groups and
//! fields of [`ExploreParams`], any of them left out. The fields left out come from the file's `preset`
//! (`hx` when absent). Read bounded ([`crate::output::read_input`]) and validated; every error is one line
//! naming the file and the field.

use super::params::{ExploreParams, Preset};
use crate::error::{Error, Result};
use crate::output::{read_input, InputKind};
use serde::Serialize;
use serde_json::{Map, Value};
use std::path::Path;

/// The `kind` of a params file.
pub const PARAMS_KIND: &str = "hx.explore_params";

/// The params file format version written and read by this build.
pub const PARAMS_VERSION: u32 = 1;

/// The groups of a params file, in the order written.
pub const PARAMS_GROUPS: [&str; 7] = [
    "slip", "stage1", "probes", "stage2", "regrasp", "balance", "safety",
];

/// A complete params file as written by [`params_file_json`].
#[derive(Serialize)]
struct ParamsFile<'a> {
    kind: &'static str,
    version: u32,
    preset: Preset,
    #[serde(flatten)]
    params: &'a ExploreParams,
}

/// The complete params file of `params` (every field), naming `preset` as its base, pretty JSON with a
/// trailing newline. Read back with [`read_params`] it gives `params` exactly.
pub fn params_file_json(params: &ExploreParams, preset: Preset) -> Result<String> {
    let f = ParamsFile {
        kind: PARAMS_KIND,
        version: PARAMS_VERSION,
        preset,
        params,
    };
    let mut s = serde_json::to_string_pretty(&f)
        .map_err(|e| Error::failed(format!("exploration parameters: {e}")))?;
    s.push('\n');
    Ok(s)
}

/// Reads and validates a params file (at most [`InputKind::Json`]'s cap): the parameters and the preset
/// they start from.
pub fn read_params(path: &Path) -> Result<(ExploreParams, Preset)> {
    let bytes = read_input(path, InputKind::Json)?;
    if let Some(message) = crate::kind::mismatch(&bytes, crate::kind::FileKind::ExploreParams) {
        return Err(Error::Json {
            path: path.to_path_buf(),
            message,
        });
    }
    parse_params(&bytes, &path.display().to_string())
}

/// Parses and validates params file contents (the parameters and the preset they start from); `src` names
/// the file in errors.
pub fn parse_params(bytes: &[u8], src: &str) -> Result<(ExploreParams, Preset)> {
    let text = std::str::from_utf8(bytes).map_err(|_| Error::Json {
        path: src.into(),
        message: "not UTF-8 text".into(),
    })?;
    let root: Value = serde_json::from_str(text).map_err(|e| syntax_error(src, text, &e))?;
    let Value::Object(root) = root else {
        return Err(Error::invalid(
            src,
            "(top level)",
            format!("a JSON object with \"kind\": \"{PARAMS_KIND}\""),
        ));
    };
    let known = ["kind", "version", "preset"];
    if let Some(k) = root
        .keys()
        .find(|k| !known.contains(&k.as_str()) && !PARAMS_GROUPS.contains(&k.as_str()))
    {
        return Err(Error::invalid_found(
            src,
            crate::error::escape(k),
            format!(
                "a known field ({}, {})",
                known.join(", "),
                PARAMS_GROUPS.join(", ")
            ),
            "an unknown field",
        ));
    }
    match root.get("kind") {
        Some(Value::String(k)) if k == PARAMS_KIND => {}
        found => return Err(wrong(src, "kind", &format!("`{PARAMS_KIND}`"), found)),
    }
    match root.get("version") {
        Some(Value::Number(v)) if v.as_u64() == Some(u64::from(PARAMS_VERSION)) => {}
        found => return Err(wrong(src, "version", &PARAMS_VERSION.to_string(), found)),
    }
    let preset = match root.get("preset") {
        None => Preset::Hx,
        Some(v) => serde_json::from_value::<Preset>(v.clone())
            .map_err(|_| wrong(src, "preset", "`hx`, `paper` or `core`", Some(v)))?,
    };
    let base = preset.params();
    let Value::Object(mut merged) = serde_json::to_value(&base)
        .map_err(|e| Error::failed(format!("exploration parameters: {e}")))?
    else {
        return Err(Error::failed("exploration parameters: not an object"));
    };
    for group in PARAMS_GROUPS {
        let Some(given) = root.get(group) else {
            continue;
        };
        let Value::Object(given) = given else {
            return Err(wrong(
                src,
                group,
                "an object of the group's fields",
                Some(given),
            ));
        };
        let Some(Value::Object(fields)) = merged.get_mut(group) else {
            return Err(Error::failed(format!(
                "exploration parameters: no group {group}"
            )));
        };
        merge_group(src, group, fields, given)?;
    }
    let params: ExploreParams =
        serde_json::from_value(Value::Object(merged)).map_err(|e| Error::Json {
            path: src.into(),
            message: crate::error::escape(&e.to_string()),
        })?;
    params.validate_in(src)?;
    Ok((params, preset))
}

/// Sets the `given` fields of `group` over the preset's `fields`, checking each name and its type.
fn merge_group(
    src: &str,
    group: &str,
    fields: &mut Map<String, Value>,
    given: &Map<String, Value>,
) -> Result<()> {
    for (k, v) in given {
        if !fields.contains_key(k) {
            let names: Vec<&str> = fields.keys().map(String::as_str).collect();
            return Err(Error::invalid_found(
                src,
                format!("{group}.{}", crate::error::escape(k)),
                format!("a field of `{group}` ({})", names.join(", ")),
                "an unknown field",
            ));
        }
        // the type of each field on its own, so the error names it
        let mut one = fields.clone();
        one.insert(k.clone(), v.clone());
        if let Err(e) = check_group(group, Value::Object(one)) {
            return Err(Error::Json {
                path: src.into(),
                message: format!(
                    "field `{group}.{}`: {}",
                    crate::error::escape(k),
                    crate::error::escape(&e.to_string())
                ),
            });
        }
    }
    for (k, v) in given {
        fields.insert(k.clone(), v.clone());
    }
    Ok(())
}

/// Deserializes one group, for its type errors.
fn check_group(group: &str, v: Value) -> serde_json::Result<()> {
    use super::params::*;
    match group {
        "slip" => serde_json::from_value::<SlipJudging>(v).map(drop),
        "stage1" => serde_json::from_value::<Stage1>(v).map(drop),
        "probes" => serde_json::from_value::<Probes>(v).map(drop),
        "stage2" => serde_json::from_value::<Stage2>(v).map(drop),
        "regrasp" => serde_json::from_value::<Regrasp>(v).map(drop),
        "balance" => serde_json::from_value::<Balance>(v).map(drop),
        _ => serde_json::from_value::<Safety>(v).map(drop),
    }
}

/// An [`Error::Invalid`] for a top-level field that is missing or wrong.
fn wrong(src: &str, field: &str, expected: &str, found: Option<&Value>) -> Error {
    match found {
        None => Error::invalid(src, field, format!("{expected} (the field is required)")),
        Some(v) => {
            let mut shown = v.to_string();
            if shown.chars().count() > 60 {
                shown = format!("{}...", shown.chars().take(60).collect::<String>());
            }
            Error::invalid_found(src, field, expected, crate::error::escape(&shown))
        }
    }
}

/// A JSON syntax error, naming the field being read where there is one (JSON has no NaN or infinity, so a
/// non-finite number is a syntax error at its field).
fn syntax_error(src: &str, text: &str, e: &serde_json::Error) -> Error {
    let offset = byte_offset(text, e.line(), e.column());
    let path = json_path_at(text, offset);
    let rest = text.get(offset.saturating_sub(1)..).unwrap_or("");
    let rest = rest.trim_start_matches([':', ' ', '\t']);
    let non_finite = ["NaN", "nan", "Infinity", "-Infinity", "inf", "-inf", "+inf"]
        .iter()
        .find(|w| rest.starts_with(*w));
    let message = match (path.is_empty(), non_finite) {
        (false, Some(w)) => format!("field `{path}`: expected a finite number, found {w} ({e})"),
        (false, None) => format!("field `{path}`: {e}"),
        (true, _) => e.to_string(),
    };
    Error::Json {
        path: src.into(),
        message: crate::error::escape(&message),
    }
}

/// The byte offset of (1-based) `line` and `column` in `text` (serde_json's error position).
fn byte_offset(text: &str, line: usize, column: usize) -> usize {
    let start: usize = text
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum();
    (start + column).min(text.len())
}

/// The dotted path of the object keys enclosing byte `offset` of JSON `text` (array elements as `[i]`):
/// `slip.threshold` for an offset inside that field's value.
fn json_path_at(text: &str, offset: usize) -> String {
    enum Frame {
        Object(Option<String>),
        Array(usize),
    }
    let mut stack: Vec<Frame> = Vec::new();
    let mut last_string: Option<String> = None;
    let mut chars = text[..offset.min(text.len())].chars();
    while let Some(c) = chars.next() {
        match c {
            '"' => {
                let mut s = String::new();
                while let Some(c) = chars.next() {
                    match c {
                        '\\' => {
                            if let Some(e) = chars.next() {
                                s.push(e);
                            }
                        }
                        '"' => break,
                        _ => s.push(c),
                    }
                }
                last_string = Some(s);
            }
            ':' => {
                if let Some(Frame::Object(key)) = stack.last_mut() {
                    *key = last_string.take();
                }
            }
            ',' => match stack.last_mut() {
                Some(Frame::Object(key)) => *key = None,
                Some(Frame::Array(i)) => *i += 1,
                None => {}
            },
            '{' => stack.push(Frame::Object(None)),
            '[' => stack.push(Frame::Array(0)),
            '}' | ']' => {
                stack.pop();
            }
            _ => {}
        }
    }
    let mut path = String::new();
    for f in &stack {
        match f {
            Frame::Object(Some(k)) => {
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(k);
            }
            Frame::Object(None) => {}
            Frame::Array(i) => path.push_str(&format!("[{i}]")),
        }
    }
    path
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_round_trips_exactly() {
        for p in Preset::ALL {
            let text = params_file_json(&p.params(), p).unwrap();
            assert_eq!(
                parse_params(text.as_bytes(), "x.json").unwrap(),
                (p.params(), p)
            );
        }
    }

    #[test]
    fn fields_left_out_come_from_the_preset() {
        let text = r#"{"kind": "hx.explore_params", "version": 1, "preset": "paper",
            "slip": {"threshold": 0.002}, "stage2": {"mode": "sequential"}}"#;
        let (p, preset) = parse_params(text.as_bytes(), "x.json").unwrap();
        assert_eq!(preset, Preset::Paper);
        let mut want = ExploreParams::paper();
        want.slip.threshold = 0.002;
        want.stage2.mode = super::super::SearchMode::Sequential;
        assert_eq!(p, want);
        let hx = parse_params(br#"{"kind": "hx.explore_params", "version": 1}"#, "x").unwrap();
        assert_eq!(hx, (ExploreParams::default(), Preset::Hx));
    }

    #[test]
    fn errors_name_the_field() {
        let cases = [
            (r#"{"kind": "hx.explore_params", "version": 1, "slip": {"thresh": 1}}"#, "slip.thresh"),
            (r#"{"kind": "hx.explore_params", "version": 1, "slipp": {}}"#, "slipp"),
            (r#"{"kind": "hx.contact", "version": 1}"#, "kind"),
            (r#"{"version": 1}"#, "kind"),
            (r#"{"kind": "hx.explore_params", "version": 2}"#, "version"),
            (r#"{"kind": "hx.explore_params", "version": 1, "preset": "fast"}"#, "preset"),
            (
                "{\"kind\": \"hx.explore_params\", \"version\": 1,\n \"slip\": {\"threshold\": NaN}}",
                "slip.threshold",
            ),
            (
                r#"{"kind": "hx.explore_params", "version": 1, "safety": {"touch_grace_s": -1}}"#,
                "safety.touch_grace_s",
            ),
            (
                r#"{"kind": "hx.explore_params", "version": 1, "balance": {"force_max": 0.5}}"#,
                "balance.force_max",
            ),
            (
                r#"{"kind": "hx.explore_params", "version": 1, "stage2": {"mode": "random"}}"#,
                "stage2.mode",
            ),
            (
                r#"{"kind": "hx.explore_params", "version": 1, "stage2": {"search_steps": 2.5}}"#,
                "stage2.search_steps",
            ),
            (
                r#"{"kind": "hx.explore_params", "version": 1, "probes": {"order": {"cone_first": {"margin": -1}}}}"#,
                "probes.order.cone_first.margin",
            ),
            (
                r#"{"kind": "hx.explore_params", "version": 1, "stage1": {"after_slip_s": 1e999}}"#,
                "stage1.after_slip_s",
            ),
        ];
        for (text, field) in cases {
            let e = parse_params(text.as_bytes(), "p.json")
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("p.json: "), "{e}");
            assert!(e.contains(field), "{field}: {e}");
            assert!(!e.contains('\n'), "{e}");
        }
    }

    #[test]
    fn json_paths_follow_nesting() {
        let t = r#"{"a": {"b": [1, {"c": x"#;
        assert_eq!(json_path_at(t, t.len()), "a.b[1].c");
        let t = r#"{"a": {"b": 1}, "d": "#;
        assert_eq!(json_path_at(t, t.len()), "d");
    }
}
