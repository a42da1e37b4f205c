//! Seeded trial variations for experiments: the object's placement and friction differ from trial to trial
//! as they do between real repetitions. The same seed gives the same variation, so the exploration and the
//! manipulation runs of one (object, seed) see the same object.

use super::{Noise, ObjectSpec};

/// Largest placement shift on the table (m), per axis.
pub const PLACEMENT_SHIFT: f64 = 0.003;
/// Largest yaw change (rad), 2 degrees.
pub const YAW_CHANGE: f64 = 0.035;
/// Largest relative friction change (10 %).
pub const FRICTION_CHANGE: f64 = 0.10;

/// The object of trial `seed`: placement shifted uniformly within +-3 mm, yaw within +-2 deg, friction
/// scaled within +-10 %. Seed 0 is the nominal object, unchanged.
pub fn vary(object: &ObjectSpec, seed: u64) -> ObjectSpec {
    let mut o = object.clone();
    if seed == 0 {
        return o;
    }
    // A stream apart from the sensor noise of the same seed.
    let mut n = Noise::new(seed ^ 0x9e37_79b9_7f4a_7c15);
    let mut sym = |a: f64| (2.0 * n.uniform() - 1.0) * a;
    o.placement.x += sym(PLACEMENT_SHIFT);
    o.placement.y += sym(PLACEMENT_SHIFT);
    o.placement.yaw += sym(YAW_CHANGE);
    o.mu *= 1.0 + sym(FRICTION_CHANGE);
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeded_variations_stay_in_their_bounds_and_repeat() {
        let o = ObjectSpec::load("obj2").unwrap();
        assert_eq!(vary(&o, 0), o);
        for seed in 1..50 {
            let v = vary(&o, seed);
            assert_eq!(v, vary(&o, seed));
            assert!((v.placement.x - o.placement.x).abs() <= PLACEMENT_SHIFT);
            assert!((v.placement.y - o.placement.y).abs() <= PLACEMENT_SHIFT);
            assert!((v.placement.yaw - o.placement.yaw).abs() <= YAW_CHANGE);
            assert!((v.mu / o.mu - 1.0).abs() <= FRICTION_CHANGE + 1e-12);
        }
        assert_ne!(vary(&o, 1).mu, vary(&o, 2).mu);
    }
}
