//! Probes (extension): the fingers that did not slip in stage 1, the thumb among them, are tilted away from
//! their centre-bound direction until they slip, which gives their normals by eq. 2.

use super::math;
use super::params::{ProbeFrame, ProbeOrder, RegraspTarget, PROBE_AZIMUTHS};
use super::procedure::{Explorer, Findings};
use super::trace::stage1_outcome;
use crate::error::Result;
use crate::hand::Hand;
use crate::log::msg::Stage;
use nalgebra::Vector3;

/// The probe direction: `f_c` tilted by `tilt` toward the azimuth `azimuth` about it (rad). The azimuth is
/// measured from `e1 = f_c x a`, `a` the palm axis least aligned with `f_c`, toward `e2 = f_c x e1`.
pub fn probe_direction(f_c: &Vector3<f64>, tilt: f64, azimuth: f64) -> Vector3<f64> {
    let f = f_c.normalize();
    let axes = [Vector3::x(), Vector3::y(), Vector3::z()];
    let a = axes
        .iter()
        .min_by(|p, q| f.dot(p).abs().total_cmp(&f.dot(q).abs()))
        .copied()
        .unwrap_or_else(Vector3::x);
    tilted(&f, &f.cross(&a).normalize(), tilt, azimuth)
}

/// The probe direction with azimuth 0 toward `toward`'s part `e1` perpendicular to `f_c` (gravity, for
/// [`ProbeFrame::Gravity`] and [`ProbeFrame::ThumbGravity`]), the azimuth measured from it toward
/// `f_c x e1`; [`probe_direction`] where that part is not finite or shorter than a tenth of `toward`
/// (`f_c` within about 6 deg of it).
pub fn probe_direction_toward(
    f_c: &Vector3<f64>,
    toward: &Vector3<f64>,
    tilt: f64,
    azimuth: f64,
) -> Vector3<f64> {
    let f = f_c.normalize();
    let perp = toward - f * f.dot(toward);
    if !perp.norm().is_finite() || perp.norm() <= 0.1 * toward.norm() {
        return probe_direction(f_c, tilt, azimuth);
    }
    tilted(&f, &perp.normalize(), tilt, azimuth)
}

/// `f` (unit) tilted by `tilt` toward `e1 cos(azimuth) + (f x e1) sin(azimuth)`, `e1` a unit vector
/// perpendicular to `f`.
fn tilted(f: &Vector3<f64>, e1: &Vector3<f64>, tilt: f64, azimuth: f64) -> Vector3<f64> {
    let e2 = f.cross(e1);
    (f * tilt.cos() + (e1 * azimuth.cos() + e2 * azimuth.sin()) * tilt.sin()).normalize()
}

impl<H: Hand + ?Sized> Explorer<'_, H> {
    /// The probe tilt: `probes.tilt_factor` times the smallest stage-1 slip angle, at most `probes.tilt_max`;
    /// with the cone searched first, at most the measured cone (median of the searched fingers' smallest
    /// slipping angles, the lower middle, which bounds the cone from above) plus the margin of `probes.order`.
    pub(super) fn probe_tilt(&self, fd: &Findings, cone_first: bool) -> f64 {
        let n = self.n;
        let theta_min = (0..n)
            .filter(|&i| fd.slip1[i])
            .map(|i| math::angle_between(&fd.f_c[i], &fd.normals[i]))
            .fold(f64::INFINITY, f64::min);
        let mut tilt = (self.p.probes.tilt_factor * theta_min).min(self.p.probes.tilt_max);
        if let (true, ProbeOrder::ConeFirst { margin }) = (cone_first, self.p.probes.order) {
            let mut alphas: Vec<f64> = (0..n)
                .filter(|&i| fd.searched_first[i])
                .map(|i| {
                    let theta = math::angle_between(&fd.f_c[i], &fd.normals[i]);
                    let angles =
                        math::search_angles(theta, &fd.online[i].2, self.p.stage2.search_steps);
                    let h: Vec<(f64, bool)> = angles
                        .iter()
                        .copied()
                        .zip(fd.online[i].2.iter().copied())
                        .collect();
                    math::min_slip_angle(theta, &h)
                })
                .collect();
            alphas.sort_by(f64::total_cmp);
            if let Some(a) = alphas.get(alphas.len().saturating_sub(1) / 2) {
                tilt = tilt.min(a + margin);
            }
        }
        tilt
    }

    /// Probes (extension): tilts the force of each finger that did not slip in stage 1 (the thumb too with
    /// `probes.fingers`) away from its centre-bound direction, at the azimuths in turn, until it slips; the slip
    /// gives its normal by eq. 2.
    pub(super) fn probes(&mut self, fd: &mut Findings, cone_first: bool) -> Result<()> {
        let n = self.n;
        let thumb = self.thumb;
        let names = self.hand.layout().fingers.clone();
        let tilt = self.probe_tilt(fd, cone_first);
        let mut targets: Vec<usize> = (0..n).filter(|&i| !fd.slip1[i] && i != thumb).collect();
        if self.p.probes.fingers.thumb() {
            targets.push(thumb);
        }
        let mut index = 0;
        for &j in &targets {
            let anchors = self.anchors_for(&[j]);
            let refs = self.regrasp_refs(&[j], &anchors);
            let gravity = match self.p.probes.frame {
                ProbeFrame::Gravity => self.hand.gravity_palm(),
                ProbeFrame::ThumbGravity if j == thumb => self.hand.gravity_palm(),
                ProbeFrame::ThumbGravity | ProbeFrame::PalmAxes => None,
            };
            for az in PROBE_AZIMUTHS.iter().take(self.p.probes.azimuths) {
                let d = match &gravity {
                    Some(g) => probe_direction_toward(&fd.f_c[j], g, tilt, az.to_radians()),
                    None => probe_direction(&fd.f_c[j], tilt, az.to_radians()),
                };
                let mut dirs = fd.normals.clone();
                dirs[j] = d;
                let fcj = fd.f_c[j];
                let safe = move |_: usize, s: &Vector3<f64>| {
                    stage1_outcome(&d, Some(*s)).map(|o| o.1).unwrap_or(fcj)
                };
                let before = self.obs.tips.clone();
                let s = self.trial(
                    Stage::Probe,
                    index,
                    dirs,
                    &[j],
                    &anchors,
                    self.p.stage2.trial_hold_s,
                    false,
                    &safe,
                )?;
                index += 1;
                let got = self.slip_normal(j, &d, s[j]);
                if let Some((_, nrm)) = got {
                    fd.normals[j] = nrm;
                    self.normals[j] = Some(nrm);
                    fd.probed[j] = true;
                    fd.search_ref[j] = d;
                }
                if j == thumb || (self.p.regrasp.target == RegraspTarget::BeforeTrial) {
                    // the thumb slid: back to its point before the probe, the others hold; it
                    // presses along f_c again (see stage 2)
                    let mut press = fd.normals.clone();
                    press[thumb] = fd.f_c[thumb];
                    self.regrasp_to(Stage::Probe, &press, &anchors, &before)?;
                } else {
                    self.regrasp(Stage::Probe, &fd.normals, &refs)?;
                }
                self.say(
                    Stage::Probe,
                    format!(
                        "{} tilted {:.1} deg at azimuth {az:.0} deg: {}",
                        names[j],
                        tilt.to_degrees(),
                        if got.is_some() {
                            "slipped, normal estimated"
                        } else {
                            "no slip"
                        }
                    ),
                );
                if got.is_some() {
                    break;
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::{probe_direction, probe_direction_toward};
    use crate::explore::math::angle_between;
    use nalgebra::Vector3;

    #[test]
    fn gravity_frame_tilts_the_first_probe_down_the_second_up() {
        // the thumb's centre-bound direction of the default hand, palm z; gravity along the palm's x
        let f_c = Vector3::new(0.03, -0.02, 1.0).normalize();
        let g = Vector3::new(9.81, 0.0, 0.0);
        let tilt = 40f64.to_radians();
        let down = probe_direction_toward(&f_c, &g, tilt, 0.0);
        let up = probe_direction_toward(&f_c, &g, tilt, std::f64::consts::PI);
        let side = probe_direction_toward(&f_c, &g, tilt, std::f64::consts::FRAC_PI_2);
        for d in [down, up, side] {
            assert!((angle_between(&d, &f_c) - tilt).abs() < 1e-12);
        }
        let gp = (g - f_c * f_c.dot(&g)).normalize();
        // the tilt of the first probe is along gravity's part perpendicular to f_c, the second against it
        assert!(angle_between(&(down - f_c * f_c.dot(&down)), &gp) < 1e-9);
        assert!(angle_between(&(up - f_c * f_c.dot(&up)), &(-gp)) < 1e-9);
        assert!((side - f_c * f_c.dot(&side)).dot(&gp).abs() < 1e-12);
        // the palm-axes frame starts elsewhere for this f_c: azimuth 0 is f_c x y, about the palm's -x
        let palm = probe_direction(&f_c, tilt, 0.0);
        assert!(angle_between(&palm, &down) > 1.0);
    }

    #[test]
    fn gravity_frame_falls_back_to_the_palm_axes_for_a_vertical_force() {
        let f_c = Vector3::new(0.0, 0.0, -1.0);
        let g = Vector3::new(0.0, 0.005, -9.81);
        for az in [0.0, 1.0, 3.0] {
            let a = probe_direction_toward(&f_c, &g, 0.5, az);
            let b = probe_direction(&f_c, 0.5, az);
            assert_eq!(a, b);
        }
    }
}
