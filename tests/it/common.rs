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
