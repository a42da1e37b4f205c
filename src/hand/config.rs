//! The hand config file (`*.hand.json`, version 1): which URDF, which links are the fingertips, which finger
//! is the thumb, and the fingertip radius. Documented in `docs/hand.md`.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Current version of the hand config format.
pub const HAND_CONFIG_VERSION: u32 = 1;

/// One finger: a name and its fingertip link.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FingerSpec {
    /// Finger name, e.g. `index`.
    pub name: String,
    /// URDF link whose origin is the fingertip centre.
    pub tip_link: String,
}

/// Contents of a hand config file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandConfig {
    /// Format version, must be 1.
    pub version: u32,
    /// URDF file, relative to the config file's folder (or absolute). Optional when the URDF is given
    /// separately.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub urdf: Option<String>,
    /// Fingers in order (the order of every per-finger vector).
    pub fingers: Vec<FingerSpec>,
    /// Name of the finger that is the opposing thumb.
    pub thumb: String,
    /// Fingertip sphere radius (m).
    pub tip_radius: f64,
}

impl HandConfig {
    /// Reads and validates a config file.
    pub fn read(path: &Path) -> Result<HandConfig> {
        let bytes = crate::output::read_file(path)?;
        if let Some(message) = crate::kind::mismatch(&bytes, crate::kind::FileKind::HandConfig) {
            return Err(Error::Json {
                path: path.to_path_buf(),
                message,
            });
        }
        Self::parse(&bytes, &path.display().to_string())
    }

    /// Parses and validates config JSON; `source` names it in errors.
    pub fn parse(bytes: &[u8], source: &str) -> Result<HandConfig> {
        let c: HandConfig = serde_json::from_slice(bytes).map_err(|e| Error::Json {
            path: source.into(),
            message: e.to_string(),
        })?;
        c.validate(source)?;
        Ok(c)
    }

    /// Checks version, finger names, thumb and radius (link names are checked against the URDF later).
    pub fn validate(&self, source: &str) -> Result<()> {
        if self.version != HAND_CONFIG_VERSION {
            return Err(Error::invalid_found(
                source,
                "version",
                format!("{HAND_CONFIG_VERSION}"),
                self.version,
            ));
        }
        if self.fingers.is_empty() {
            return Err(Error::invalid(source, "fingers", "at least one finger"));
        }
        for (i, f) in self.fingers.iter().enumerate() {
            if f.name.is_empty() {
                return Err(Error::invalid(
                    source,
                    format!("fingers[{i}].name"),
                    "a non-empty name",
                ));
            }
            if f.tip_link.is_empty() {
                return Err(Error::invalid(
                    source,
                    format!("fingers[{i}].tip_link"),
                    "a link name",
                ));
            }
            if self.fingers[..i].iter().any(|g| g.name == f.name) {
                return Err(Error::invalid_found(
                    source,
                    format!("fingers[{i}].name"),
                    "unique finger names",
                    &f.name,
                ));
            }
            if self.fingers[..i].iter().any(|g| g.tip_link == f.tip_link) {
                return Err(Error::invalid_found(
                    source,
                    format!("fingers[{i}].tip_link"),
                    "a different tip link for each finger",
                    &f.tip_link,
                ));
            }
        }
        if !self.fingers.iter().any(|f| f.name == self.thumb) {
            let names: Vec<&str> = self.fingers.iter().map(|f| f.name.as_str()).collect();
            return Err(Error::invalid_found(
                source,
                "thumb",
                format!("one of the finger names ({})", names.join(", ")),
                &self.thumb,
            ));
        }
        if !(self.tip_radius.is_finite() && self.tip_radius >= 0.0) {
            return Err(Error::invalid_found(
                source,
                "tip_radius",
                "a finite radius >= 0 (m)",
                self.tip_radius,
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_allegro_config_round_trips() {
        let c = HandConfig::parse(
            super::super::hand_model::ALLEGRO_CONFIG.as_bytes(),
            "allegro",
        )
        .unwrap();
        assert_eq!(c.fingers.len(), 4);
        assert_eq!(c.thumb, "thumb");
        let text = serde_json::to_vec(&c).unwrap();
        assert_eq!(HandConfig::parse(&text, "again").unwrap(), c);
    }

    #[test]
    fn duplicate_names_and_bad_radius_are_rejected() {
        let dup = br#"{"version":1,"fingers":[{"name":"a","tip_link":"x"},{"name":"a","tip_link":"y"}],"thumb":"a","tip_radius":0.01}"#;
        let m = HandConfig::parse(dup, "c.json").unwrap_err().to_string();
        assert!(m.contains("fingers[1].name"), "{m}");
        let same_tip = br#"{"version":1,"fingers":[{"name":"a","tip_link":"x"},{"name":"b","tip_link":"x"}],"thumb":"a","tip_radius":0.01}"#;
        assert!(HandConfig::parse(same_tip, "c.json")
            .unwrap_err()
            .to_string()
            .contains("fingers[1].tip_link"));
        let neg =
            br#"{"version":1,"fingers":[{"name":"a","tip_link":"x"}],"thumb":"a","tip_radius":-1}"#;
        assert!(HandConfig::parse(neg, "c.json")
            .unwrap_err()
            .to_string()
            .contains("tip_radius"));
        let missing = br#"{"version":1,"fingers":[{"name":"a","tip_link":"x"}],"tip_radius":0.01}"#;
        let m = HandConfig::parse(missing, "c.json")
            .unwrap_err()
            .to_string();
        assert!(m.contains("c.json") && m.contains("thumb"), "{m}");
    }
}
