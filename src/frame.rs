//! Virtual object frame (paper Sec. IV-A, eq. 1).
