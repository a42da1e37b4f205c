//! Helpers shared by the test modules.

/// Writes `data` on channel `channel` of `w` as message `sequence`, logged and published at `t_ns`.
pub fn write_at<W: std::io::Write + std::io::Seek>(
    w: &mut mcap::Writer<W>,
    channel: u16,
    sequence: u32,
    t_ns: u64,
    data: &[u8],
) {
    w.write_to_known_channel(
        &mcap::records::MessageHeader {
            channel_id: channel,
            sequence,
            log_time: t_ns,
            publish_time: t_ns,
        },
        data,
    )
    .unwrap();
}

/// A 2 s task file (kind `hx.task`): a small translation and turn, for record runs that need a demonstration's
/// channels but not a built-in task's 16 s.
pub const SHORT_TASK: &str = r#"{"version": 1, "name": "short", "duration": 2.0, "keyframes": [
    {"t": 0.0, "position": [0, 0, 0], "rpy": [0, 0, 0]},
    {"t": 2.0, "position": [0, -0.005, 0.005], "rpy": [0.01, 0, 0]}]}"#;
