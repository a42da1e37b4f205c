//! `hx inspect`: a profile of any MCAP file.
