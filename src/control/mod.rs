//! The hybrid force/position manipulation controller (paper eq. 8).
