//! The display channels of a run log: `/tf`, `/tf_static` and the 3D scene (`/scene`, `/scene/cones`,
//! `/scene/object`), written once per display tick ([`RunChannels::display_tick`]).

use super::super::msg::{self, Pose};
use super::super::ros2::{self as r2, Point};
use super::super::{frames, scene, ChannelId, LogFormat, LogWriter};
use super::RunChannels;
use crate::error::Result;
use nalgebra::Isometry3;

/// What `/tf` draws of a hand at a display tick ([`RunChannels::hand_tf`], [`RunChannels::display_tick`]).
#[derive(Clone, Copy)]
pub struct HandFrames<'a> {
    /// The palm's pose in the world, where it is known.
    pub palm: Option<Isometry3<f64>>,
    /// The hand's kinematic model, for its links (none: no links).
    pub model: Option<&'a crate::hand::HandModel>,
    /// The joint values.
    pub q: &'a nalgebra::DVector<f64>,
    /// Object frames, each placed in the palm frame.
    pub objects: &'a [(&'a str, Isometry3<f64>)],
}

/// `palm_link -> frame` for each cone, placing it at its contact (`names`: the cones' frames, in order).
fn cone_transforms<'a>(
    cones: &[scene::ConeAt],
    names: &'a [String],
) -> Vec<(&'static str, &'a str, Isometry3<f64>)> {
    cones
        .iter()
        .zip(names)
        .map(|(c, n)| (frames::PALM, n.as_str(), c.pose))
        .collect()
}

impl RunChannels {
    /// Frame transforms at `t` (`tf2_msgs/msg/TFMessage`): `(parent, child, pose of child in parent)`.
    pub fn tf(
        &mut self,
        w: &mut LogWriter,
        t: f64,
        transforms: &[(&str, &str, Isometry3<f64>)],
    ) -> Result<()> {
        let Some(ch) = self.tf else { return Ok(()) };
        self.write_tf(w, ch, t, transforms)
    }

    /// `/tf` of a hand at `t`: `world -> palm_link` (where the palm's world pose is known), every URDF joint
    /// of the hand's model at its joint values (the hand's links), and `palm_link -> name` for each object
    /// frame.
    pub fn hand_tf(&mut self, w: &mut LogWriter, t: f64, hand: &HandFrames) -> Result<()> {
        self.hand_tf_with(w, t, hand, &[])
    }

    /// A display tick: one `/tf` message with the hand ([`RunChannels::hand_tf`], where there is one: `hx
    /// explore`'s trace has none), its object frames and the frames of the scene's friction cones; then the
    /// scene: contacts and force arrows on `/scene`, and the cones' geometry on `/scene/cones` when a cone
    /// appears, disappears (a `DELETE`) or changes its mu. One `/tf` message per tick, so a viewer that keeps
    /// the last one before a seek has every frame. A log without `/tf` gets the cones placed by their poses on
    /// `/scene/cones` every tick.
    pub fn display_tick(
        &mut self,
        w: &mut LogWriter,
        hand: Option<&HandFrames>,
        s: &scene::SceneTick,
    ) -> Result<()> {
        let cones = match (self.scene, self.scene_cones) {
            (Some(_), Some(_)) => scene::cones(s),
            _ => Vec::new(),
        };
        let names = self.cone_frame_names(&cones);
        let placed = match self.tf {
            Some(_) => cone_transforms(&cones, &names),
            None => Vec::new(),
        };
        match (hand, self.tf) {
            (Some(h), _) => self.hand_tf_with(w, s.t, h, &placed)?,
            (None, Some(tf)) if !placed.is_empty() => self.write_tf(w, tf, s.t, &placed)?,
            (None, _) => {}
        }
        let Some(ch) = self.scene else { return Ok(()) };
        w.write_ros(ch, s.t, &scene::tick_markers(s))?;
        let Some(cones_ch) = self.scene_cones else {
            return Ok(());
        };
        if self.tf.is_none() {
            if cones.is_empty() {
                return Ok(());
            }
            return w.write_ros(cones_ch, s.t, &scene::placed_cone_markers(s.t, &cones));
        }
        self.cone_geometry(w, s.t, &cones)
    }

    fn hand_tf_with(
        &mut self,
        w: &mut LogWriter,
        t: f64,
        hand: &HandFrames,
        extra: &[(&str, &str, Isometry3<f64>)],
    ) -> Result<()> {
        let HandFrames {
            palm,
            model,
            q,
            objects,
        } = *hand;
        if self.tf.is_none() {
            return Ok(());
        }
        let links = model
            .map(|m| frames::link_transforms(m, q))
            .unwrap_or_default();
        // fixed joints once on /tf_static (a JSON log has no /tf_static: with the others on /tf)
        let split = self.tf_static.is_some();
        if split && !self.static_sent {
            let fixed: Vec<(&str, &str, Isometry3<f64>)> = links
                .iter()
                .filter(|l| l.3)
                .map(|(p, c, x, _)| (*p, *c, *x))
                .collect();
            self.tf_static(w, t, &fixed)?;
            self.static_sent = true;
        }
        let mut all: Vec<(&str, &str, Isometry3<f64>)> =
            Vec::with_capacity(links.len() + objects.len() + extra.len() + 1);
        if let Some(p) = palm {
            all.push((frames::WORLD, frames::PALM, p));
        }
        all.extend(
            links
                .iter()
                .filter(|l| !(split && l.3))
                .map(|(p, c, x, _)| (*p, *c, *x)),
        );
        all.extend(objects.iter().map(|(c, x)| (frames::PALM, *c, *x)));
        all.extend_from_slice(extra);
        self.tf(w, t, &all)
    }

    /// The object's shape (`/scene/object`, once; in the `object` frame).
    pub fn scene_object(
        &mut self,
        w: &mut LogWriter,
        t: f64,
        parts: &[crate::sim::Part],
    ) -> Result<()> {
        match self.scene_object {
            Some(ch) => w.write_ros(ch, t, &scene::object_markers(t, parts)),
            None => Ok(()),
        }
    }

    /// The frames the cones are drawn in.
    fn cone_frame_names(&self, cones: &[scene::ConeAt]) -> Vec<String> {
        cones
            .iter()
            .map(|c| self.cone_frame_name(c.set, c.finger))
            .collect()
    }

    /// The frame a cone is drawn in ([`scene::cone_frame`]; the names are made once per log).
    fn cone_frame_name(&self, set: usize, finger: usize) -> String {
        match self.cone_frames[set.min(1)].get(finger) {
            Some(f) => f.clone(),
            None => scene::cone_frame(set, &finger.to_string()),
        }
    }

    /// `/scene/cones` when the cones differ from the last ones drawn (appeared, gone, or another mu).
    fn cone_geometry(&mut self, w: &mut LogWriter, t: f64, cones: &[scene::ConeAt]) -> Result<()> {
        let Some(cones_ch) = self.scene_cones else {
            return Ok(());
        };
        let now: Vec<(usize, usize, u64)> = cones
            .iter()
            .map(|c| (c.set, c.finger, c.mu.to_bits()))
            .collect();
        if now != self.cones_sent {
            let before: Vec<(usize, usize)> =
                self.cones_sent.iter().map(|(s, f, _)| (*s, *f)).collect();
            let m = scene::cone_markers(t, cones, &before, |set, finger| {
                self.cone_frame_name(set, finger)
            });
            w.write_ros(cones_ch, t, &m)?;
            self.cones_sent = now;
        }
        Ok(())
    }

    /// Fixed frame transforms (`/tf_static`; a JSON log has no such channel and puts them on `/tf`).
    pub fn tf_static(
        &mut self,
        w: &mut LogWriter,
        t: f64,
        transforms: &[(&str, &str, Isometry3<f64>)],
    ) -> Result<()> {
        match self.tf_static.or(self.tf) {
            Some(ch) => self.write_tf(w, ch, t, transforms),
            None => Ok(()),
        }
    }

    fn write_tf(
        &self,
        w: &mut LogWriter,
        ch: ChannelId,
        t: f64,
        transforms: &[(&str, &str, Isometry3<f64>)],
    ) -> Result<()> {
        let rounded: Vec<(&str, &str, [f64; 3], [f64; 4])> = transforms
            .iter()
            .map(|(p, c, iso)| {
                let (x, q) = self.res.pose(&Pose::from_isometry(t, iso));
                (*p, *c, x, q)
            })
            .collect();
        match self.format {
            LogFormat::Ros2 => {
                let transforms: Vec<r2::wire::TransformStamped> = rounded
                    .iter()
                    .map(|(p, c, x, q)| r2::wire::TransformStamped {
                        header: r2::wire::Header::new(t, p),
                        child_frame_id: c,
                        transform: r2::Transform {
                            translation: Point::from_array(x),
                            rotation: r2::RosPose::new(x, q).orientation,
                        },
                    })
                    .collect();
                w.write_wire(
                    ch,
                    t,
                    &r2::wire::TfMessage {
                        transforms: &transforms,
                    },
                )
            }
            LogFormat::Json => w.write(
                ch,
                t,
                &msg::FrameTransforms {
                    transforms: rounded
                        .iter()
                        .map(|(p, c, x, q)| msg::FrameTransform {
                            timestamp: msg::FoxgloveTime::from_secs(t),
                            parent_frame_id: p.to_string(),
                            child_frame_id: c.to_string(),
                            translation: msg::FoxgloveVector3 {
                                x: x[0],
                                y: x[1],
                                z: x[2],
                            },
                            rotation: msg::FoxgloveQuaternion {
                                x: q[0],
                                y: q[1],
                                z: q[2],
                                w: q[3],
                            },
                        })
                        .collect(),
                },
            ),
        }
    }
}
