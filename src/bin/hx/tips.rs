//! The simulated hand's fingertip options, one declaration for the commands that build a simulated hand.

use hx::sim::{TipContactModel, TipPosition};

/// `--tip-position` (`hx sim`, `hx explore`, `hx manipulate`, `hx benchmark`).
#[derive(clap::Args)]
pub struct TipPositionArg {
    /// Fingertip position reported by the simulated hand: `contact-point` (the true contact point, as a
    /// contact-location sensor would give it) or `fingertip` (the tip sphere's centre by forward kinematics,
    /// offset to the first touch's contact, as the paper's hand measures it); docs/sim.md.
    #[arg(long, value_enum, default_value_t = TipPosition::ContactPoint)]
    pub tip_position: TipPosition,
}

/// `--tip-contact` and `--tip-position` (`hx sim`, `hx explore`, `hx manipulate`).
#[derive(clap::Args)]
pub struct TipArgs {
    /// Fingertip contact: `point` (the rigid sphere's point contact), `patch` (the OMD dome's contact patch,
    /// whose friction also resists a twist about the contact normal) or `dome` (the patch on the dome's
    /// compliance; articulated hand only); docs/sim.md.
    #[arg(long, value_enum, default_value_t = TipContactModel::Point)]
    pub tip_contact: TipContactModel,
    #[command(flatten)]
    pub position: TipPositionArg,
}
