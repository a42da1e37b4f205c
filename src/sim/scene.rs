//! The one place where a simulated experiment is set up: the object (loaded, and varied per trial), the
//! simulated hand around it, the pre-grasp, and the run information every log of a simulated run carries.
//!
//! Every simulated entry (`hx sim`, `hx record`, `hx explore`, `hx manipulate`) starts from a [`Scene`];
//! what it then does with the hand goes through the [`crate::hand::Hand`] trait.

use super::contact::TipContactModel;
use super::hand::{Fidelity, SimConfig, SimHand};
use super::object::ObjectSpec;
use super::sense::TipPosition;
use super::variation::vary;
use crate::error::Result;
use crate::hand::HandModel;
use crate::log::RunInfo;

/// Whether the object of a scene is the trial's variation of it or the nominal one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjectVariation {
    /// Placement and friction varied by the seed ([`super::variation::vary`]; seed 0 is nominal): the
    /// repetitions of an experiment.
    Seeded,
    /// The object exactly as its file says; the seed drives the sensor noise only (`hx sim`).
    Nominal,
}

/// What to set up.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneOptions {
    /// Built-in object name (`obj1`..`obj3`) or object file.
    pub object: String,
    /// Simulator fidelity.
    pub fidelity: Fidelity,
    /// Seed of the object's variation and of the sensor noise.
    pub seed: u64,
    /// Whether the seed varies the object.
    pub variation: ObjectVariation,
    /// The fingertips' contact model.
    pub tip_contact: TipContactModel,
    /// Which point of each fingertip the hand reports as its position.
    pub tip_position: TipPosition,
}

impl SceneOptions {
    /// A trial of `object` on the `fidelity` hand, varied by `seed`.
    pub fn trial(object: &str, fidelity: Fidelity, seed: u64) -> Self {
        SceneOptions {
            object: object.to_string(),
            fidelity,
            seed,
            variation: ObjectVariation::Seeded,
            tip_contact: TipContactModel::Point,
            tip_position: TipPosition::ContactPoint,
        }
    }

    /// The same scene with the fingertip contact `tip_contact`.
    pub fn with_tip_contact(self, tip_contact: TipContactModel) -> Self {
        SceneOptions {
            tip_contact,
            ..self
        }
    }

    /// The same scene with the fingertip position `tip_position`.
    pub fn with_tip_position(self, tip_position: TipPosition) -> Self {
        SceneOptions {
            tip_position,
            ..self
        }
    }
}

/// A simulated hand with an object on the table in front of it.
pub struct Scene {
    /// The object as placed (after variation).
    pub object: ObjectSpec,
    /// The hand.
    pub hand: SimHand,
    /// The seed.
    pub seed: u64,
}

impl Scene {
    /// Loads the object, varies it as asked and builds the hand in its open pre-grasp (not yet closed:
    /// [`SimHand::pregrasp`]).
    pub fn new(opts: &SceneOptions) -> Result<Scene> {
        let object = load_object(&opts.object, opts.seed, opts.variation)?;
        let model = HandModel::allegro()?;
        let mut cfg = SimConfig::for_fidelity(opts.fidelity);
        cfg.physics.tip_contact = opts.tip_contact.for_tip(model.tip_radius);
        cfg.tip_position = opts.tip_position;
        let hand = SimHand::with_model(model, object.clone(), opts.fidelity, opts.seed, cfg)?;
        Ok(Scene {
            object,
            hand,
            seed: opts.seed,
        })
    }

    /// [`Scene::new`], then closes the fingers on the object ([`SimHand::pregrasp`]).
    pub fn grasped(opts: &SceneOptions) -> Result<Scene> {
        let mut s = Scene::new(opts)?;
        s.hand.pregrasp()?;
        Ok(s)
    }

    /// The run information of a log of this scene: the command line, the seed, the object's source, and the
    /// object's name, the fidelity and the true friction coefficient (for reports only), and the fingertip
    /// contact and position where they are not the defaults (point contact, contact point).
    pub fn run_info(&self, command_line: &str) -> RunInfo {
        let mut info = RunInfo::new(command_line);
        info.seed = Some(self.seed);
        info.inputs
            .insert("object".into(), self.object.source.clone());
        for (k, v) in [
            ("object", self.object.name.clone()),
            ("fidelity", self.hand.fidelity().as_str().to_string()),
            ("true_mu", self.object.mu.to_string()),
        ] {
            info.extra.insert(k.to_string(), v);
        }
        let tip_contact = self.hand.config().physics.tip_contact;
        if tip_contact != super::contact::TipContact::Point {
            info.extra
                .insert("tip_contact".into(), tip_contact.describe());
        }
        let tip_position = self.hand.config().tip_position;
        if tip_position != TipPosition::ContactPoint {
            info.extra
                .insert("tip_position".into(), tip_position.as_str().to_string());
        }
        info
    }
}

/// The object `name_or_path`, varied by `seed` where asked.
pub fn load_object(
    name_or_path: &str,
    seed: u64,
    variation: ObjectVariation,
) -> Result<ObjectSpec> {
    let object = ObjectSpec::load(name_or_path)?;
    Ok(match variation {
        ObjectVariation::Seeded => vary(&object, seed),
        ObjectVariation::Nominal => object,
    })
}
