//! The simulated world (rapier3d): table, object, articulated hand, sensors.
