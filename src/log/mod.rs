//! The MCAP log layer.
