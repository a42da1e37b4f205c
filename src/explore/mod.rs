//! Haptic exploration (paper Sec. IV-B): stage 1 normals, stage 2 friction cone search, slip detection.
