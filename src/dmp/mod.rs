//! Dynamical movement primitives: learning a demonstrated object trajectory and reproducing it.
