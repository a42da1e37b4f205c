//! The simulated hand's fidelities and settings.

use super::world::PhysicsSettings;
use crate::error::{Error, Result};

/// The default grasp force toward the centre held after the pre-grasp (N per finger,
/// [`SimConfig::hold_force`]); also the normal force the patch contact's radius is sized for.
pub const HOLD_FORCE: f64 = 1.0;

/// How the hand is simulated. The articulated hand is the default; the fingertips fidelity is for fast sweeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Fidelity {
    /// The hand as rapier multibodies from the URDF, one per finger (`docs/sim.md`).
    #[default]
    Articulated,
    /// Rotation-locked fingertip spheres driven by Cartesian forces.
    Fingertips,
}

impl std::str::FromStr for Fidelity {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "articulated" => Ok(Fidelity::Articulated),
            "fingertips" => Ok(Fidelity::Fingertips),
            _ => Err(Error::invalid_found(
                "--fidelity",
                "fidelity",
                "articulated or fingertips",
                s,
            )),
        }
    }
}

impl Fidelity {
    /// Its name on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Fidelity::Articulated => "articulated",
            Fidelity::Fingertips => "fingertips",
        }
    }
}

/// Sensor and controller settings of the simulated hand.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// Physics settings (dt is the control period too).
    pub physics: PhysicsSettings,
    /// Force sensor noise, standard deviation per axis (N).
    pub force_noise: f64,
    /// Touch threshold on the measured force magnitude (N).
    pub touch_threshold: f64,
    /// Encoder noise, standard deviation (rad).
    pub encoder_noise: f64,
    /// Fingertip position noise, standard deviation per axis (m) (the encoders' effect through FK).
    pub tip_noise: f64,
    /// Which point of each fingertip is reported as its position.
    pub tip_position: super::sense::TipPosition,
    /// Marker tracker rate (Hz).
    pub marker_rate: f64,
    /// Marker position noise, standard deviation per axis (m).
    pub marker_position_noise: f64,
    /// Marker rotation noise, standard deviation per axis (rad).
    pub marker_rotation_noise: f64,
    /// Cartesian stiffness of the tip position controller (N/m), both fidelities (articulated: through `J^T`).
    pub tip_stiffness: f64,
    /// Cartesian damping of the tip position controller (N s/m), both fidelities (articulated: through `J^T`).
    pub tip_damping: f64,
    /// Damping of a free tip (joint friction seen at the tip, N s/m).
    pub tip_free_damping: f64,
    /// Effective mass of a finger at its tip (kg).
    pub tip_mass: f64,
    /// Largest arm speed (m/s).
    pub arm_speed: f64,
    /// Grasp force toward the centre held after the pre-grasp (N per finger).
    pub hold_force: f64,
    /// Joint position controller stiffness, articulated fidelity, for `joint_targets` (tip targets use
    /// `tip_stiffness`) (N m/rad). 10 N m/rad gives a tip stiffness
    /// of the order of the fingertips fidelity's Cartesian 1000 N/m at the finger's ~0.1 m reach (5 N m/rad let
    /// a lifted obj1 sag 1.3 mm in the grasp; 10: 0.7 mm).
    pub joint_stiffness: f64,
    /// Joint position controller damping, articulated fidelity, for `joint_targets` (N m s/rad).
    pub joint_damping: f64,
    /// Joint damping without joint targets (force control, or tip targets), articulated fidelity (N m s/rad).
    pub joint_free_damping: f64,
    /// Joint-limit avoidance of the articulated fidelity's fingers (N m/rad): a torque pulling each joint toward
    /// the middle of its range, projected into the null space of its finger's tip Jacobian, so that it moves
    /// a finger along the postures that keep its tip where it is and adds nothing to the tip force.
    pub null_space_stiffness: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            physics: PhysicsSettings::default(),
            force_noise: 0.01,
            touch_threshold: 0.1,
            encoder_noise: 2e-4,
            tip_noise: 5e-5,
            tip_position: super::sense::TipPosition::ContactPoint,
            marker_rate: 30.0,
            marker_position_noise: 5e-4,
            marker_rotation_noise: 0.5f64.to_radians(),
            tip_stiffness: 1000.0,
            tip_damping: 8.0,
            tip_free_damping: 0.2,
            tip_mass: 0.03,
            arm_speed: 0.05,
            hold_force: HOLD_FORCE,
            joint_stiffness: 10.0,
            joint_damping: 0.1,
            joint_free_damping: 0.005,
            null_space_stiffness: 0.1,
        }
    }
}

impl SimConfig {
    /// The default settings of a fidelity: [`SimConfig::default`], with [`PhysicsSettings::articulated`] for the
    /// articulated hand.
    pub fn for_fidelity(fidelity: Fidelity) -> SimConfig {
        match fidelity {
            Fidelity::Fingertips => SimConfig::default(),
            Fidelity::Articulated => SimConfig {
                physics: PhysicsSettings::articulated(),
                ..SimConfig::default()
            },
        }
    }
}
