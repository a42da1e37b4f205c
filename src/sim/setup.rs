//! The table of the simulated setup's physical parameters, each with its source (`data/setup.json`,
//! `docs/setup.md`). The tests below hold every value the simulator uses equal to the table's entry.

use crate::error::{Error, Result};
use serde::Deserialize;
use std::collections::HashSet;

/// The `kind` of a setup table file.
pub const SETUP_KIND: &str = "hx.setup";
/// The setup table format version this reader understands.
pub const SETUP_VERSION: u32 = 1;
/// The setup table shipped with hx.
pub const SETUP_JSON: &str = include_str!("../../data/setup.json");

/// Which part of the setup a parameter belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum Group {
    /// Object mass, placement, restitution, gravity.
    #[serde(rename = "objects")]
    Objects,
    /// Friction coefficients.
    #[serde(rename = "friction")]
    Friction,
    /// Fingertip geometry and mass.
    #[serde(rename = "fingertips")]
    Fingertips,
    /// Fingertip force sensors.
    #[serde(rename = "force sensors")]
    ForceSensors,
    /// The marker tracker.
    #[serde(rename = "marker tracker")]
    MarkerTracker,
    /// Hand links and joints (masses, damping, friction, encoders).
    #[serde(rename = "hand joints")]
    HandJoints,
    /// Controller gains of the simulated hand and arm.
    #[serde(rename = "controller")]
    Controller,
    /// Time step and contact solver settings.
    #[serde(rename = "simulator numerics")]
    SimulatorNumerics,
    /// Method parameters the controllers assume (not physical).
    #[serde(rename = "method")]
    Method,
}

/// How the value used relates to its source.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum Agreement {
    /// The value is the source's (or lies within the source's range).
    #[serde(rename = "agrees")]
    Agrees,
    /// The source gives another value or range (`source_value`, `range`).
    #[serde(rename = "differs from source")]
    DiffersFromSource,
    /// No source gives the value: it is a stated assumption (with a range where one is known).
    #[serde(rename = "assumption")]
    Assumption,
}

/// One parameter of the setup.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Parameter {
    /// Unique name, e.g. `object.obj1.mass`.
    pub id: String,
    /// Its group in `docs/setup.md`.
    pub group: Group,
    /// What it is.
    pub description: String,
    /// The value the simulator uses (SI).
    pub value: f64,
    /// Its unit (`1` for dimensionless).
    pub unit: String,
    /// A citation, or `assumption` with why.
    pub source: String,
    /// How the value relates to the source.
    pub agreement: Agreement,
    /// The source's value, in words, where it gives one.
    #[serde(default)]
    pub source_value: Option<String>,
    /// The source's (or the assumption's) range `[low, high]`, where one is given.
    #[serde(default)]
    pub range: Option<[f64; 2]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SetupFile {
    kind: String,
    version: u32,
    #[serde(default)]
    #[allow(dead_code)]
    description: String,
    parameters: Vec<Parameter>,
}

/// The setup table: every physical parameter of the simulated setup.
#[derive(Debug, Clone, PartialEq)]
pub struct SetupTable {
    /// The parameters, in file order.
    pub parameters: Vec<Parameter>,
}

impl SetupTable {
    /// The table shipped with hx ([`SETUP_JSON`]).
    pub fn builtin() -> Result<SetupTable> {
        SetupTable::from_json_str("data/setup.json", SETUP_JSON)
    }

    /// Parses and validates a setup table; `source` names it in errors.
    pub fn from_json_str(source: &str, text: &str) -> Result<SetupTable> {
        let f: SetupFile = serde_json::from_str(text).map_err(|e| Error::Json {
            path: source.into(),
            message: e.to_string(),
        })?;
        crate::error::check_kind_version(
            source,
            (&f.kind, SETUP_KIND),
            (f.version, SETUP_VERSION),
        )?;
        if f.parameters.is_empty() {
            return Err(Error::invalid(
                source,
                "parameters",
                "at least one parameter",
            ));
        }
        let mut ids = HashSet::new();
        for (i, p) in f.parameters.iter().enumerate() {
            check_parameter(source, i, p)?;
            if !ids.insert(p.id.as_str()) {
                return Err(Error::invalid_found(
                    source,
                    format!("parameters[{i}].id"),
                    "an id not used before",
                    &p.id,
                ));
            }
        }
        Ok(SetupTable {
            parameters: f.parameters,
        })
    }

    /// The parameter named `id`.
    pub fn get(&self, id: &str) -> Option<&Parameter> {
        self.parameters.iter().find(|p| p.id == id)
    }
}

fn check_parameter(source: &str, i: usize, p: &Parameter) -> Result<()> {
    let field = |name: &str| format!("parameters[{i}].{name}");
    for (name, text) in [
        ("id", &p.id),
        ("description", &p.description),
        ("unit", &p.unit),
        ("source", &p.source),
    ] {
        if text.trim().is_empty() {
            return Err(Error::invalid(source, field(name), "a non-empty string"));
        }
    }
    if !p.value.is_finite() {
        return Err(Error::invalid_found(
            source,
            field("value"),
            "a finite number",
            p.value,
        ));
    }
    if let Some([lo, hi]) = p.range {
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(Error::invalid_found(
                source,
                field("range"),
                "[low, high] with finite low <= high",
                format!("[{lo}, {hi}]"),
            ));
        }
        if p.agreement == Agreement::Agrees && !(lo..=hi).contains(&p.value) {
            return Err(Error::invalid_found(
                source,
                field("agreement"),
                "\"differs from source\" for a value outside the range",
                "\"agrees\"",
            ));
        }
    }
    match p.agreement {
        Agreement::Assumption if !p.source.contains("assumption") => Err(Error::invalid(
            source,
            field("source"),
            "a source that says \"assumption\" and why, for agreement \"assumption\"",
        )),
        Agreement::DiffersFromSource if p.source_value.is_none() && p.range.is_none() => {
            Err(Error::invalid(
                source,
                field("source_value"),
                "the source's value or range, for agreement \"differs from source\"",
            ))
        }
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{
        ManipulateParams, DEFAULT_GFO_BOUNDS, DEFAULT_MU, DEFAULT_VSF_SQUEEZE_PER_WEIGHT,
    };
    use crate::grasp::REST_LENGTH_RATIO;
    use crate::hand::HandModel;
    use crate::hand::Shape;
    use crate::sim::articulated::{ARM_DAMPING, ARM_STIFFNESS};
    use crate::sim::contact::{
        DomeCompliance, PatchContact, DOME_POISSON_RATIO, DOME_YOUNGS_MODULUS,
        PATCH_REFERENCE_FORCE,
    };
    use crate::sim::variation::{FRICTION_CHANGE, PLACEMENT_SHIFT, YAW_CHANGE};
    use crate::sim::world::{GRAVITY, HIGH_FRICTION, OBJECT_RESTITUTION};
    use crate::sim::{Fidelity, ObjectSpec, SimConfig};

    /// Every value the simulated setup uses, by its id in the table. An id may appear more than once (the
    /// same value used in two places); each must equal the table's entry.
    fn code_values() -> Vec<(String, f64)> {
        let mut v: Vec<(String, f64)> = Vec::new();
        let mut put = |id: &str, x: f64| v.push((id.to_string(), x));
        for fidelity in [Fidelity::Fingertips, Fidelity::Articulated] {
            let c = SimConfig::for_fidelity(fidelity);
            put("sim.force_noise", c.force_noise);
            put("sim.touch_threshold", c.touch_threshold);
            put("sim.encoder_noise", c.encoder_noise);
            put("sim.tip_noise", c.tip_noise);
            put("sim.marker_rate", c.marker_rate);
            put("sim.marker_position_noise", c.marker_position_noise);
            put("sim.marker_rotation_noise", c.marker_rotation_noise);
            put("sim.tip_stiffness", c.tip_stiffness);
            put("sim.tip_damping", c.tip_damping);
            put("sim.tip_free_damping", c.tip_free_damping);
            put("sim.tip_mass", c.tip_mass);
            put("sim.arm_speed", c.arm_speed);
            put("sim.hold_force", c.hold_force);
            put("sim.joint_stiffness", c.joint_stiffness);
            put("sim.joint_damping", c.joint_damping);
            put("sim.joint_free_damping", c.joint_free_damping);
            put("sim.null_space_stiffness", c.null_space_stiffness);
            let p = c.physics;
            put("physics.dt", p.dt);
            put("sensor.force_rate", 1.0 / p.dt);
            put("sensor.joint_state_rate", crate::log::JOINT_STATE_RATE);
            put("physics.contact_hz", p.contact_hz);
            put("physics.static_contact_hz", p.static_contact_hz);
            put("physics.damping_ratio", p.damping_ratio);
            put("physics.prediction_distance", p.prediction_distance);
            let name = fidelity.as_str();
            put(
                &format!("physics.{name}.solver_iterations"),
                p.solver_iterations as f64,
            );
            put(
                &format!("physics.{name}.pgs_iterations"),
                p.pgs_iterations as f64,
            );
        }
        for name in crate::sim::object::builtin_names() {
            let o = ObjectSpec::load(name).unwrap();
            put(&format!("object.{name}.mass"), o.mass);
            put(&format!("object.{name}.mu"), o.mu);
        }
        put("friction.hand_and_table", f64::from(HIGH_FRICTION));
        put("object.restitution", f64::from(OBJECT_RESTITUTION));
        put("world.gravity", GRAVITY);
        put("variation.placement_shift", PLACEMENT_SHIFT);
        put("variation.yaw_change", YAW_CHANGE);
        put("variation.friction_change", FRICTION_CHANGE);
        put("arm.stiffness", f64::from(ARM_STIFFNESS));
        put("arm.damping", f64::from(ARM_DAMPING));
        let hand = HandModel::allegro().unwrap();
        put("hand.tip_radius", hand.tip_radius);
        put("fingertips.dome_youngs_modulus", DOME_YOUNGS_MODULUS);
        put("fingertips.dome_poisson_ratio", DOME_POISSON_RATIO);
        put("fingertips.patch_reference_force", PATCH_REFERENCE_FORCE);
        let patch = PatchContact::omd_dome(hand.tip_radius);
        put("fingertips.patch_radius", patch.radius);
        put("fingertips.patch_points", patch.points as f64);
        let dome = DomeCompliance::omd_dome(hand.tip_radius);
        put("fingertips.dome_stiffness", dome.stiffness);
        for f in &hand.fingers {
            let sensor = dome.with_mass(hand.tree.links[f.tip_link].inertial.mass);
            put("fingertips.dome_mass", sensor.mass);
            put("fingertips.dome_damping", sensor.damping);
        }
        for f in &hand.fingers {
            for g in &hand.tree.links[f.tip_link].collisions {
                if let Shape::Sphere { radius } = g.shape {
                    put("hand.tip_radius", radius);
                }
            }
        }
        for l in &hand.tree.links {
            if l.inertial.mass > 0.0 {
                put(&format!("hand.mass.{}", l.name), l.inertial.mass);
            }
        }
        for &j in &hand.tree.actuated {
            let j = &hand.tree.joints[j];
            put("hand.joint_damping", j.damping);
            put("hand.joint_effort", j.effort);
            put("hand.joint_velocity", j.velocity);
        }
        // The kinematic tree keeps no joint friction: read the URDF's `<dynamics friction="...">` itself.
        for part in crate::hand::hand_model::ALLEGRO_URDF
            .split("friction=\"")
            .skip(1)
        {
            let value = part.split('"').next().unwrap();
            put("hand.joint_friction", value.parse().unwrap());
        }
        put("method.vsf_rest_length_ratio", REST_LENGTH_RATIO);
        put(
            "method.vsf_squeeze_per_weight",
            DEFAULT_VSF_SQUEEZE_PER_WEIGHT,
        );
        put("method.default_mu", DEFAULT_MU);
        put("method.gfo_f_min", DEFAULT_GFO_BOUNDS.f_min);
        put("method.gfo_f_max", DEFAULT_GFO_BOUNDS.f_max);
        let m = ManipulateParams::default();
        put("method.object_mass", m.mass);
        put("world.gravity", -m.gravity_palm.z);
        v
    }

    fn same(table: f64, code: f64) -> bool {
        table == code || (table - code).abs() <= 1e-12 * code.abs().max(table.abs())
    }

    #[test]
    fn every_value_the_simulator_uses_equals_its_table_entry() {
        let table = SetupTable::builtin().unwrap();
        let values = code_values();
        let mut mismatches = Vec::new();
        for (id, x) in &values {
            match table.get(id) {
                None => mismatches.push(format!("{id} = {x}: not in data/setup.json")),
                Some(p) if !same(p.value, *x) => {
                    mismatches.push(format!("{id}: code {x}, data/setup.json {}", p.value))
                }
                Some(_) => {}
            }
        }
        let used: HashSet<&str> = values.iter().map(|(id, _)| id.as_str()).collect();
        for p in &table.parameters {
            if !used.contains(p.id.as_str()) {
                mismatches.push(format!(
                    "{}: in data/setup.json, not used by the code",
                    p.id
                ));
            }
        }
        assert!(mismatches.is_empty(), "{}", mismatches.join("\n"));
        // The walk covered the hand: one mass per URDF link with mass, 16 joints, 4 tip spheres.
        assert_eq!(
            values
                .iter()
                .filter(|(id, _)| id == "hand.joint_damping")
                .count(),
            16
        );
        assert_eq!(
            values
                .iter()
                .filter(|(id, _)| id == "hand.tip_radius")
                .count(),
            5
        );
        assert_eq!(
            values
                .iter()
                .filter(|(id, _)| id.starts_with("hand.mass."))
                .count(),
            21
        );
    }

    #[test]
    fn every_entry_has_a_source_and_assumptions_say_so() {
        let table = SetupTable::builtin().unwrap();
        for p in &table.parameters {
            assert!(!p.source.trim().is_empty(), "{}", p.id);
            if p.agreement == Agreement::Assumption {
                assert!(p.source.contains("assumption"), "{}", p.id);
            }
            if let Some([lo, hi]) = p.range {
                assert!(lo <= hi, "{}", p.id);
            }
        }
        // Every group of docs/setup.md has entries.
        for g in [
            Group::Objects,
            Group::Friction,
            Group::Fingertips,
            Group::ForceSensors,
            Group::MarkerTracker,
            Group::HandJoints,
            Group::Controller,
            Group::SimulatorNumerics,
            Group::Method,
        ] {
            assert!(table.parameters.iter().any(|p| p.group == g), "{g:?}");
        }
    }

    #[test]
    fn the_docs_table_lists_every_entry() {
        let doc = include_str!("../../docs/setup.md");
        let table = SetupTable::builtin().unwrap();
        for p in &table.parameters {
            assert!(
                doc.contains(&format!("`{}`", p.id)),
                "docs/setup.md lacks {}",
                p.id
            );
        }
    }

    fn one(p: &str) -> String {
        format!(r#"{{"kind":"hx.setup","version":1,"parameters":[{p}]}}"#)
    }

    const GOOD: &str = r#"{"id":"a","group":"objects","description":"d","value":1.0,"unit":"kg","source":"s","agreement":"agrees"}"#;

    #[test]
    fn bad_tables_are_refused_naming_the_field() {
        assert!(SetupTable::from_json_str("t", &one(GOOD)).is_ok());
        let err = |text: &str| {
            SetupTable::from_json_str("t.json", text)
                .unwrap_err()
                .to_string()
        };
        let e = err(&one(&GOOD.replace(r#""source":"s""#, r#""source":" ""#)));
        assert!(
            e.contains("t.json") && e.contains("parameters[0].source"),
            "{e}"
        );
        let e = err(&one(
            &GOOD.replace(r#""agreement":"agrees""#, r#""agreement":"assumption""#)
        ));
        assert!(
            e.contains("parameters[0].source") && e.contains("assumption"),
            "{e}"
        );
        let e = err(&one(&GOOD.replace(
            r#""agreement":"agrees""#,
            r#""agreement":"differs from source""#,
        )));
        assert!(e.contains("parameters[0].source_value"), "{e}");
        let e = err(&one(&GOOD.replace(
            r#""agreement":"agrees""#,
            r#""agreement":"agrees","range":[2.0,3.0]"#,
        )));
        assert!(e.contains("parameters[0].agreement"), "{e}");
        let e = err(&one(&GOOD.replace(
            r#""agreement":"agrees""#,
            r#""agreement":"agrees","range":[3.0,2.0]"#,
        )));
        assert!(e.contains("parameters[0].range"), "{e}");
        let e = err(&one(&format!("{GOOD},{GOOD}")));
        assert!(e.contains("parameters[1].id"), "{e}");
        let e = err(&one(GOOD).replace("hx.setup", "hx.object"));
        assert!(e.contains("kind") && e.contains("hx.setup"), "{e}");
        let e = err(&one(GOOD).replace(r#""version":1"#, r#""version":2"#));
        assert!(e.contains("version"), "{e}");
        let e = err(&one(&GOOD.replace("objects", "planets")));
        assert!(e.contains("t.json") && e.contains("planets"), "{e}");
        let e = err(r#"{"kind":"hx.setup","version":1,"parameters":[]}"#);
        assert!(e.contains("parameters"), "{e}");
    }
}
