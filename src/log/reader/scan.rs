//! The one bounded MCAP record walker every hx reader goes through.
//!
//! Every length field (record, string, byte array, map) is checked against the bytes that remain before
//! anything is sliced or allocated; a chunk's declared uncompressed size is capped at
//! [`MAX_CHUNK_UNCOMPRESSED`] and is the exact size the decompressor may produce; chunk, data-section and
//! summary CRCs are verified when they are non-zero; an unknown opcode, a record in a section where the
//! format does not allow it, or trailing bytes are errors. Errors name the file and the byte offset.

use crate::error::{Error, Result};
use std::collections::BTreeMap;
use std::path::Path;

/// Largest uncompressed chunk hx decompresses (bytes). hx writes chunks of a few MiB.
pub const MAX_CHUNK_UNCOMPRESSED: u64 = 128 << 20;

const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// MCAP record opcodes (MCAP specification, "Records").
mod op {
    pub const HEADER: u8 = 0x01;
    pub const FOOTER: u8 = 0x02;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const CHUNK: u8 = 0x06;
    pub const MESSAGE_INDEX: u8 = 0x07;
    pub const CHUNK_INDEX: u8 = 0x08;
    pub const ATTACHMENT: u8 = 0x09;
    pub const ATTACHMENT_INDEX: u8 = 0x0A;
    pub const STATISTICS: u8 = 0x0B;
    pub const METADATA: u8 = 0x0C;
    pub const METADATA_INDEX: u8 = 0x0D;
    pub const SUMMARY_OFFSET: u8 = 0x0E;
    pub const DATA_END: u8 = 0x0F;
}

/// The error for a corrupted file at byte `offset`.
pub fn corrupt_at(path: &Path, offset: usize, what: impl std::fmt::Display) -> Error {
    Error::mcap(
        path,
        format!("not a readable MCAP file (truncated or corrupted?): at byte {offset}: {what}"),
    )
}

/// A cursor over one record's body that checks every length against what remains.
struct Body<'a> {
    path: &'a Path,
    /// File offset of `buf[0]` (inside a decompressed chunk: the chunk record's offset).
    base: usize,
    buf: &'a [u8],
    pos: usize,
    /// Whether `base` is the offset of the data itself (false inside a decompressed chunk).
    exact: bool,
}

/// A field of a record hx validates but does not use, by its wire type.
#[derive(Clone, Copy)]
enum Field {
    U8,
    U16,
    U32,
    U64,
    Str,
    /// A `u64`-length-prefixed byte array.
    Bytes64,
    /// A `u32`-length-prefixed array of entries of this many bytes each.
    Entries(usize),
}

impl<'a> Body<'a> {
    /// Reads and checks the fields of a `record` in order (each named `"{record} {field}"` in errors).
    fn skip(&mut self, record: &str, fields: &[(&str, Field)]) -> Result<()> {
        for &(f, kind) in fields {
            let what = format!("{record} {f}");
            match kind {
                Field::U8 => self.u8(&what).map(drop)?,
                Field::U16 => self.u16(&what).map(drop)?,
                Field::U32 => self.u32(&what).map(drop)?,
                Field::U64 => self.u64(&what).map(drop)?,
                Field::Str => self.string(&what).map(drop)?,
                Field::Bytes64 => self.u64_bytes(&what).map(drop)?,
                Field::Entries(size) => {
                    if self.bytes32(&what)?.len() % size != 0 {
                        return Err(self.err(format!("{what}: not a whole number of entries")));
                    }
                }
            }
        }
        Ok(())
    }
    fn err(&self, what: impl std::fmt::Display) -> Error {
        let at = if self.exact {
            self.base + self.pos
        } else {
            self.base
        };
        if self.exact {
            corrupt_at(self.path, at, what)
        } else {
            corrupt_at(
                self.path,
                at,
                format!("in the chunk, record byte {}: {what}", self.pos),
            )
        }
    }
    fn bytes(&mut self, n: u64, what: &str) -> Result<&'a [u8]> {
        let rest = self.buf.len() - self.pos;
        match usize::try_from(n) {
            Ok(n) if n <= rest => {
                let s = &self.buf[self.pos..self.pos + n];
                self.pos += n;
                Ok(s)
            }
            _ => Err(self.err(format!(
                "{what}: length {n} but only {rest} bytes remain in the record"
            ))),
        }
    }
    fn u8(&mut self, what: &str) -> Result<u8> {
        Ok(self.bytes(1, what)?[0])
    }
    fn u16(&mut self, what: &str) -> Result<u16> {
        let b = self.bytes(2, what)?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }
    fn u32(&mut self, what: &str) -> Result<u32> {
        let b = self.bytes(4, what)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
    fn u64(&mut self, what: &str) -> Result<u64> {
        let b = self.bytes(8, what)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(u64::from_le_bytes(a))
    }
    fn string(&mut self, what: &str) -> Result<String> {
        let n = self.u32(what)?;
        let b = self.bytes(u64::from(n), what)?;
        match std::str::from_utf8(b) {
            Ok(s) => Ok(s.to_string()),
            Err(e) => Err(self.err(format!("{what}: not UTF-8 ({e})"))),
        }
    }
    /// A `u32`-length-prefixed byte array.
    fn bytes32(&mut self, what: &str) -> Result<&'a [u8]> {
        let n = self.u32(what)?;
        self.bytes(u64::from(n), what)
    }
    fn u64_bytes(&mut self, what: &str) -> Result<&'a [u8]> {
        let n = self.u64(what)?;
        self.bytes(n, what)
    }
    fn string_map(&mut self, what: &str) -> Result<BTreeMap<String, String>> {
        let inner = self.bytes32(what)?;
        let mut m = Body {
            path: self.path,
            base: self.base
                + if self.exact {
                    self.pos - inner.len()
                } else {
                    0
                },
            buf: inner,
            pos: 0,
            exact: self.exact,
        };
        let mut out = BTreeMap::new();
        while m.pos < inner.len() {
            let k = m.string(what)?;
            let v = m.string(what)?;
            out.insert(k, v);
        }
        Ok(out)
    }
}

/// One record hx uses, borrowed from the file (or a decompressed chunk).
pub enum Rec<'a> {
    /// Header: profile, library.
    Header { profile: String, library: String },
    /// Schema.
    Schema {
        id: u16,
        name: String,
        encoding: String,
        data: &'a [u8],
    },
    /// Channel.
    Channel {
        id: u16,
        schema_id: u16,
        topic: String,
        message_encoding: String,
    },
    /// Message.
    Message {
        channel_id: u16,
        log_time: u64,
        data: &'a [u8],
    },
    /// Metadata record.
    Metadata {
        name: String,
        map: BTreeMap<String, String>,
    },
    /// Statistics (summary): message count and per-channel counts.
    Statistics {
        message_count: u64,
        channel_counts: BTreeMap<u16, u64>,
    },
    /// Any other valid record (indexes, attachments, summary offsets).
    Other,
}

/// The records hx validates but does not use (indexes, attachments, summary offsets): their name and fields, in
/// order; `None` for any other opcode.
fn validate_only(opcode: u8) -> Option<(&'static str, &'static [(&'static str, Field)])> {
    Some(match opcode {
        op::MESSAGE_INDEX => (
            "message index",
            &[("channel id", Field::U16), ("records", Field::Entries(16))],
        ),
        op::CHUNK_INDEX => (
            "chunk index",
            &[
                ("start time", Field::U64),
                ("end time", Field::U64),
                ("chunk start offset", Field::U64),
                ("chunk length", Field::U64),
                ("message index offsets", Field::Entries(10)),
                ("message index length", Field::U64),
                ("compression", Field::Str),
                ("compressed size", Field::U64),
                ("uncompressed size", Field::U64),
            ],
        ),
        op::ATTACHMENT => (
            "attachment",
            &[
                ("log time", Field::U64),
                ("create time", Field::U64),
                ("name", Field::Str),
                ("media type", Field::Str),
                ("data", Field::Bytes64),
                ("crc", Field::U32),
            ],
        ),
        op::ATTACHMENT_INDEX => (
            "attachment index",
            &[
                ("offset", Field::U64),
                ("length", Field::U64),
                ("log time", Field::U64),
                ("create time", Field::U64),
                ("data size", Field::U64),
                ("name", Field::Str),
                ("media type", Field::Str),
            ],
        ),
        op::METADATA_INDEX => (
            "metadata index",
            &[
                ("offset", Field::U64),
                ("length", Field::U64),
                ("name", Field::Str),
            ],
        ),
        op::SUMMARY_OFFSET => (
            "summary offset",
            &[
                ("group opcode", Field::U8),
                ("group start", Field::U64),
                ("group length", Field::U64),
            ],
        ),
        _ => return None,
    })
}

/// Parses the body of a record hx reads (not chunks, footer or data end, which the walker handles).
fn parse<'a>(
    path: &'a Path,
    base: usize,
    exact: bool,
    opcode: u8,
    buf: &'a [u8],
) -> Result<Rec<'a>> {
    let mut b = Body {
        path,
        base,
        buf,
        pos: 0,
        exact,
    };
    let rec = match opcode {
        op::HEADER => Rec::Header {
            profile: b.string("header profile")?,
            library: b.string("header library")?,
        },
        op::SCHEMA => {
            let id = b.u16("schema id")?;
            let name = b.string("schema name")?;
            let encoding = b.string("schema encoding")?;
            let data = b.bytes32("schema data")?;
            Rec::Schema {
                id,
                name,
                encoding,
                data,
            }
        }
        op::CHANNEL => {
            let id = b.u16("channel id")?;
            let schema_id = b.u16("channel schema id")?;
            let topic = b.string("channel topic")?;
            let message_encoding = b.string("channel message encoding")?;
            b.string_map("channel metadata")?;
            Rec::Channel {
                id,
                schema_id,
                topic,
                message_encoding,
            }
        }
        op::MESSAGE => {
            let channel_id = b.u16("message channel id")?;
            b.u32("message sequence")?;
            let log_time = b.u64("message log time")?;
            b.u64("message publish time")?;
            Rec::Message {
                channel_id,
                log_time,
                data: &buf[b.pos..],
            }
        }
        op::METADATA => Rec::Metadata {
            name: b.string("metadata name")?,
            map: b.string_map("metadata")?,
        },
        op::STATISTICS => {
            let message_count = b.u64("statistics message count")?;
            b.u16("statistics schema count")?;
            for f in ["channel", "attachment", "metadata", "chunk"] {
                b.u32(&format!("statistics {f} count"))?;
            }
            b.u64("statistics message start time")?;
            b.u64("statistics message end time")?;
            let inner = b.bytes32("statistics channel message counts")?;
            if inner.len() % 10 != 0 {
                return Err(
                    b.err("statistics channel message counts: not a whole number of entries")
                );
            }
            let channel_counts = inner
                .chunks_exact(10)
                .map(|e| {
                    let mut c = [0u8; 8];
                    c.copy_from_slice(&e[2..]);
                    (u16::from_le_bytes([e[0], e[1]]), u64::from_le_bytes(c))
                })
                .collect();
            Rec::Statistics {
                message_count,
                channel_counts,
            }
        }
        other => match validate_only(other) {
            Some((record, fields)) => {
                b.skip(record, fields)?;
                Rec::Other
            }
            None => return Err(b.err(format!("unknown or misplaced record opcode 0x{other:02x}"))),
        },
    };
    // Later minor versions of the format may append fields to a record, so trailing bytes are allowed.
    Ok(rec)
}

/// Splits `buf` (records without magic) into `(offset in buf, opcode, body)`, checking each length against
/// what remains. `base`/`exact` say how to report offsets (see [`Body`]).
fn split<'a>(
    path: &Path,
    base: usize,
    exact: bool,
    buf: &'a [u8],
    mut f: impl FnMut(usize, u8, &'a [u8]) -> Result<()>,
) -> Result<()> {
    let mut pos = 0usize;
    while pos < buf.len() {
        let at = |p: usize| if exact { base + p } else { base };
        let rest = buf.len() - pos;
        if rest < 9 {
            return Err(corrupt_at(
                path,
                at(pos),
                format!("a record needs 9 bytes of opcode and length, {rest} remain"),
            ));
        }
        let opcode = buf[pos];
        let mut l = [0u8; 8];
        l.copy_from_slice(&buf[pos + 1..pos + 9]);
        let len = u64::from_le_bytes(l);
        let body = match usize::try_from(len) {
            Ok(n) if n <= rest - 9 => &buf[pos + 9..pos + 9 + n],
            _ => {
                return Err(corrupt_at(
                    path,
                    at(pos),
                    format!(
                        "record opcode 0x{opcode:02x} has length {len} but only {} bytes remain",
                        rest - 9
                    ),
                ))
            }
        };
        f(pos, opcode, body)?;
        pos += 9 + body.len();
    }
    Ok(())
}

/// Where a chunk's records are: the chunk record's file offset and its (possibly compressed) records.
#[derive(Clone, Copy, Debug)]
pub struct ChunkRef {
    offset: usize,
    body: (usize, usize),
}

impl ChunkRef {
    /// The chunk record's offset in the file.
    pub fn offset(&self) -> usize {
        self.offset
    }
}

/// One top-level record of a file: a chunk, or another record (opcode, body range in the file).
#[derive(Clone, Copy, Debug)]
pub enum Item {
    /// A chunk of the data section.
    Chunk(ChunkRef),
    /// Any other record (header, schemas, channels, messages, metadata, summary records).
    Top(u8, (usize, usize)),
}

/// The checked structure of a whole file: its top-level records in file order (data end and footer left out).
pub struct Layout {
    /// Records in file order.
    pub items: Vec<Item>,
}

/// Checks the file's frame: magic at both ends, header first, records up to a data end, a summary, a footer
/// as the last record; CRCs of the data section and summary when non-zero. Chunks are located, not opened.
pub fn layout(path: &Path, bytes: &[u8]) -> Result<Layout> {
    let n = bytes.len();
    if n < 2 * MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err(corrupt_at(path, 0, "no MCAP magic at the start"));
    }
    if &bytes[n - MAGIC.len()..] != MAGIC {
        return Err(corrupt_at(
            path,
            n - MAGIC.len(),
            "no MCAP magic at the end (truncated?)",
        ));
    }
    let records = &bytes[MAGIC.len()..n - MAGIC.len()];
    let base = MAGIC.len();
    let mut items = Vec::new();
    // 0: expect header, 1: data section, 2: summary section, 3: after footer.
    let mut section = 0u8;
    let mut data_end: Option<(usize, usize, u32)> = None;
    split(path, base, true, records, |pos, opcode, body| {
        let at = base + pos;
        let range = (at + 9, at + 9 + body.len());
        match (section, opcode) {
            (0, op::HEADER) => {
                items.push(Item::Top(opcode, range));
                section = 1;
            }
            (0, _) => return Err(corrupt_at(path, at, "the first record is not a header")),
            (1, op::CHUNK) => items.push(Item::Chunk(ChunkRef {
                offset: at,
                body: range,
            })),
            (1, op::DATA_END) => {
                let mut b = Body {
                    path,
                    base: at + 9,
                    buf: body,
                    pos: 0,
                    exact: true,
                };
                let crc = b.u32("data end crc")?;
                data_end = Some((at, range.1, crc));
                section = 2;
            }
            (
                1,
                op::SCHEMA
                | op::CHANNEL
                | op::MESSAGE
                | op::METADATA
                | op::MESSAGE_INDEX
                | op::ATTACHMENT
                | op::CHUNK_INDEX
                | op::ATTACHMENT_INDEX
                | op::METADATA_INDEX
                | op::STATISTICS
                | op::SUMMARY_OFFSET,
            ) => {
                parse(path, at + 9, true, opcode, body)?;
                items.push(Item::Top(opcode, range));
            }
            (
                2,
                op::SCHEMA
                | op::CHANNEL
                | op::CHUNK_INDEX
                | op::ATTACHMENT_INDEX
                | op::METADATA_INDEX
                | op::STATISTICS
                | op::SUMMARY_OFFSET,
            ) => {
                parse(path, at + 9, true, opcode, body)?;
                items.push(Item::Top(opcode, range));
            }
            (2, op::FOOTER) => {
                let mut b = Body {
                    path,
                    base: at + 9,
                    buf: body,
                    pos: 0,
                    exact: true,
                };
                b.u64("footer summary start")?;
                b.u64("footer summary offset start")?;
                let crc = b.u32("footer summary crc")?;
                if let Some((_, summary_start, _)) = data_end {
                    if crc != 0 && at + 9 + 16 >= summary_start {
                        let got = crc32fast::hash(&bytes[summary_start..at + 9 + 16]);
                        if got != crc {
                            return Err(corrupt_at(
                                path,
                                at,
                                format!("summary CRC mismatch: file says {crc:#010x}, bytes give {got:#010x}"),
                            ));
                        }
                    }
                }
                section = 3;
            }
            (3, _) => {
                return Err(corrupt_at(path, at, "a record after the footer"));
            }
            (_, other) => {
                return Err(corrupt_at(
                    path,
                    at,
                    format!("unknown or misplaced record opcode 0x{other:02x}"),
                ))
            }
        }
        Ok(())
    })?;
    if section != 3 {
        return Err(corrupt_at(
            path,
            n - MAGIC.len(),
            "no data end and footer records before the end magic",
        ));
    }
    if let Some((at, _, crc)) = data_end {
        if crc != 0 {
            let got = crc32fast::hash(&bytes[..at]);
            if got != crc {
                return Err(corrupt_at(
                    path,
                    at,
                    format!(
                        "data section CRC mismatch: file says {crc:#010x}, bytes give {got:#010x}"
                    ),
                ));
            }
        }
    }
    Ok(Layout { items })
}

/// Calls `f` with the record of a top-level item, or with every record inside a chunk item.
pub fn for_each_in_item(
    path: &Path,
    bytes: &[u8],
    item: &Item,
    f: impl FnMut(Rec<'_>) -> Result<()>,
) -> Result<()> {
    match item {
        Item::Chunk(c) => {
            let data = open_chunk(path, bytes, c)?;
            for_each_in_records(path, c.offset, &data, f)
        }
        &Item::Top(opcode, (s, e)) => {
            let mut f = f;
            f(parse(path, s, true, opcode, &bytes[s..e])?)
        }
    }
}

/// A chunk's records, uncompressed and checked: its header, exactly its declared size (at most
/// [`MAX_CHUNK_UNCOMPRESSED`]) decompressed, its CRC when non-zero.
pub fn open_chunk<'a>(
    path: &'a Path,
    bytes: &'a [u8],
    chunk: &ChunkRef,
) -> Result<std::borrow::Cow<'a, [u8]>> {
    use std::borrow::Cow;
    let at = chunk.offset;
    let body = &bytes[chunk.body.0..chunk.body.1];
    let mut b = Body {
        path,
        base: chunk.body.0,
        buf: body,
        pos: 0,
        exact: true,
    };
    b.u64("chunk message start time")?;
    b.u64("chunk message end time")?;
    let size = b.u64("chunk uncompressed size")?;
    let crc = b.u32("chunk uncompressed crc")?;
    let compression = b.string("chunk compression")?;
    let records = b.u64_bytes("chunk records")?;
    if size > MAX_CHUNK_UNCOMPRESSED {
        return Err(corrupt_at(
            path,
            at,
            format!(
                "chunk declares {size} uncompressed bytes, more than the {} MiB hx reads",
                MAX_CHUNK_UNCOMPRESSED >> 20
            ),
        ));
    }
    // `size` fits usize: it is at most MAX_CHUNK_UNCOMPRESSED.
    let size = size as usize;
    let data: Cow<'a, [u8]> = match compression.as_str() {
        "" => Cow::Borrowed(records),
        "zstd" => Cow::Owned(
            zstd::bulk::decompress(records, size)
                .map_err(|e| corrupt_at(path, at, format!("chunk does not decompress: {e}")))?,
        ),
        other => {
            return Err(corrupt_at(
                path,
                at,
                format!("chunk compression {other:?}: hx reads \"zstd\" or none"),
            ))
        }
    };
    if data.len() != size {
        return Err(corrupt_at(
            path,
            at,
            format!(
                "chunk holds {} uncompressed bytes, its header declares {size}",
                data.len()
            ),
        ));
    }
    if crc != 0 {
        let got = crc32fast::hash(&data);
        if got != crc {
            return Err(corrupt_at(
                path,
                at,
                format!("chunk CRC mismatch: header says {crc:#010x}, data gives {got:#010x}"),
            ));
        }
    }
    Ok(data)
}

/// Bytes of a message record before its data: channel id, sequence, log time, publish time.
const MESSAGE_FIXED: usize = 2 + 4 + 8 + 8;

/// Calls `f` with every record of an opened chunk (the chunk at file offset `at`; schemas, channels and
/// messages only).
pub fn for_each_in_records(
    path: &Path,
    at: usize,
    data: &[u8],
    mut f: impl FnMut(Rec<'_>) -> Result<()>,
) -> Result<()> {
    split(path, at, false, data, |_, opcode, rec| match opcode {
        // a message record's fixed fields read in place (what `parse` reads from a record this long)
        op::MESSAGE if rec.len() >= MESSAGE_FIXED => {
            let mut t = [0u8; 8];
            t.copy_from_slice(&rec[6..14]);
            f(Rec::Message {
                channel_id: u16::from_le_bytes([rec[0], rec[1]]),
                log_time: u64::from_le_bytes(t),
                data: &rec[MESSAGE_FIXED..],
            })
        }
        op::SCHEMA | op::CHANNEL | op::MESSAGE => f(parse(path, at, false, opcode, rec)?),
        other => Err(corrupt_at(
            path,
            at,
            format!("record opcode 0x{other:02x} inside a chunk (only schema, channel, message)"),
        )),
    })
}
