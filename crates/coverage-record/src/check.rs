//! A structural check of an MCAP file before the mcap crate parses it.
//!
//! The mcap crate's reader is built for streams: it trusts a record's
//! length and reserves that much before it knows whether the bytes exist,
//! so a length of `u64::MAX` or a chunk that claims 4 GB uncompressed
//! panics or aborts it. This walk follows the MCAP specification's record
//! layouts and checks every length and offset against the bytes that hold
//! it, so that what reaches the crate is at least well framed. It reads
//! only; it allocates nothing in proportion to a length field.

use std::fmt;

/// The 8 bytes an MCAP file starts and ends with.
pub const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// Opcodes of the specification's records.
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

/// Where a file is malformed: the byte offset of the field and what is
/// wrong with it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Malformed {
    /// Offset in the file of the field at fault.
    pub offset: u64,
    /// What is wrong.
    pub what: String,
}

impl fmt::Display for Malformed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "byte {}: {}", self.offset, self.what)
    }
}

/// Checks the framing of a whole MCAP file: the magic at both ends, every
/// record's length within the file, every length-prefixed field within its
/// record, every chunk uncompressed and as long as it says, and every
/// offset of the summary inside the file.
///
/// # Errors
/// The first [`Malformed`] field found.
pub fn check(bytes: &[u8]) -> Result<(), Malformed> {
    let file_len = bytes.len() as u64;
    if bytes.len() < 2 * MAGIC.len() || !bytes.starts_with(MAGIC) {
        return Err(Malformed {
            offset: 0,
            what: "not an MCAP file (no magic at the start)".into(),
        });
    }
    if !bytes.ends_with(MAGIC) {
        return Err(Malformed {
            offset: file_len - MAGIC.len() as u64,
            what: "no MCAP magic at the end (the file is truncated or was not closed)".into(),
        });
    }
    let body = &bytes[MAGIC.len()..bytes.len() - MAGIC.len()];
    let mut records = Cursor::new(body, MAGIC.len() as u64);
    let mut footer_seen = false;
    while !records.is_empty() {
        if footer_seen {
            return Err(records.fault("a record after the footer"));
        }
        let (opcode, mut rec) = records.record()?;
        match opcode {
            op::FOOTER => {
                footer_seen = true;
                footer(&mut rec, file_len)?;
            }
            op::CHUNK => chunk(&mut rec)?,
            _ => record(opcode, &mut rec, file_len)?,
        }
    }
    if !footer_seen {
        return Err(records.fault("no footer record before the closing magic"));
    }
    Ok(())
}

/// A record outside a chunk (other than chunks and the footer).
fn record(opcode: u8, r: &mut Cursor<'_>, file_len: u64) -> Result<(), Malformed> {
    match opcode {
        op::HEADER => {
            r.string("header's profile")?;
            r.string("header's library")?;
        }
        op::SCHEMA | op::CHANNEL | op::MESSAGE => in_chunk(opcode, r)?,
        op::MESSAGE_INDEX => {
            r.u16("message index's channel")?;
            let entries = r.prefixed32("message index's entries")?;
            if entries.remaining() % 16 != 0 {
                return Err(entries.fault_at_start("message index entries are not 16 bytes each"));
            }
        }
        op::CHUNK_INDEX => {
            r.u64("chunk index's start time")?;
            r.u64("chunk index's end time")?;
            let start = r.u64("chunk index's chunk offset")?;
            let length = r.u64("chunk index's chunk length")?;
            r.within(start, length, file_len, "chunk index's chunk")?;
            r.map("chunk index's message index offsets", Entry::U16U64)?;
            r.u64("chunk index's message index length")?;
            r.string("chunk index's compression")?;
            r.u64("chunk index's compressed size")?;
            r.u64("chunk index's uncompressed size")?;
        }
        op::ATTACHMENT => {
            r.u64("attachment's log time")?;
            r.u64("attachment's create time")?;
            r.string("attachment's name")?;
            r.string("attachment's media type")?;
            r.prefixed64("attachment's data")?;
            r.u32("attachment's crc")?;
        }
        op::ATTACHMENT_INDEX => {
            let start = r.u64("attachment index's offset")?;
            let length = r.u64("attachment index's length")?;
            r.within(start, length, file_len, "attachment index's attachment")?;
            r.u64("attachment index's log time")?;
            r.u64("attachment index's create time")?;
            r.u64("attachment index's data size")?;
            r.string("attachment index's name")?;
            r.string("attachment index's media type")?;
        }
        op::STATISTICS => {
            r.u64("statistics' message count")?;
            r.u16("statistics' schema count")?;
            for what in ["channel", "attachment", "metadata", "chunk"] {
                r.u32(what)?;
            }
            r.u64("statistics' start time")?;
            r.u64("statistics' end time")?;
            r.map("statistics' channel message counts", Entry::U16U64)?;
        }
        op::METADATA => {
            r.string("metadata's name")?;
            r.map("metadata's entries", Entry::Strings)?;
        }
        op::METADATA_INDEX => {
            let start = r.u64("metadata index's offset")?;
            let length = r.u64("metadata index's length")?;
            r.within(start, length, file_len, "metadata index's metadata")?;
            r.string("metadata index's name")?;
        }
        op::SUMMARY_OFFSET => {
            r.u8("summary offset's opcode")?;
            let start = r.u64("summary offset's group start")?;
            let length = r.u64("summary offset's group length")?;
            r.within(start, length, file_len, "summary offset's group")?;
        }
        op::DATA_END => {
            r.u32("data end's crc")?;
        }
        // Opcodes the specification reserves or leaves to applications:
        // their length was checked, their body is skipped.
        _ => {}
    }
    Ok(())
}

/// The records a chunk may hold.
fn in_chunk(opcode: u8, r: &mut Cursor<'_>) -> Result<(), Malformed> {
    match opcode {
        op::SCHEMA => {
            r.u16("schema's id")?;
            r.string("schema's name")?;
            r.string("schema's encoding")?;
            r.prefixed32("schema's data")?;
        }
        op::CHANNEL => {
            r.u16("channel's id")?;
            r.u16("channel's schema id")?;
            r.string("channel's topic")?;
            r.string("channel's message encoding")?;
            r.map("channel's metadata", Entry::Strings)?;
        }
        op::MESSAGE => {
            r.u16("message's channel")?;
            r.u32("message's sequence")?;
            r.u64("message's log time")?;
            r.u64("message's publish time")?;
        }
        _ => {
            return Err(Malformed {
                offset: r.base,
                what: format!("record of opcode {opcode:#04x} inside a chunk"),
            })
        }
    }
    Ok(())
}

fn chunk(r: &mut Cursor<'_>) -> Result<(), Malformed> {
    r.u64("chunk's start time")?;
    r.u64("chunk's end time")?;
    let uncompressed = r.u64("chunk's uncompressed size")?;
    r.u32("chunk's crc")?;
    let at = r.offset();
    let compression = r.string("chunk's compression")?;
    if !compression.is_empty() {
        return Err(Malformed {
            offset: at,
            what: format!("compressed chunks ({compression:?}) are not supported"),
        });
    }
    let at = r.offset();
    let mut inner = r.prefixed64("chunk's records")?;
    if inner.remaining() != uncompressed {
        return Err(Malformed {
            offset: at,
            what: format!(
                "an uncompressed chunk of {} bytes says it holds {uncompressed}",
                inner.remaining()
            ),
        });
    }
    while !inner.is_empty() {
        let (opcode, mut rec) = inner.record()?;
        in_chunk(opcode, &mut rec)?;
    }
    Ok(())
}

fn footer(r: &mut Cursor<'_>, file_len: u64) -> Result<(), Malformed> {
    let at = r.offset();
    let summary = r.u64("footer's summary start")?;
    let offsets = r.u64("footer's summary offset start")?;
    r.u32("footer's summary crc")?;
    for start in [summary, offsets] {
        if start > at {
            return Err(Malformed {
                offset: at,
                what: format!(
                    "footer points at byte {start}, past itself (file of {file_len} bytes)"
                ),
            });
        }
    }
    Ok(())
}

/// What a map's entries are.
#[derive(Clone, Copy)]
enum Entry {
    /// string → string
    Strings,
    /// u16 → u64
    U16U64,
}

/// A bounded view of part of the file, which knows where it starts.
struct Cursor<'a> {
    bytes: &'a [u8],
    at: usize,
    /// Offset in the file of `bytes[0]`.
    base: u64,
}

impl<'a> Cursor<'a> {
    fn new(bytes: &'a [u8], base: u64) -> Self {
        Self { bytes, at: 0, base }
    }

    fn offset(&self) -> u64 {
        self.base + self.at as u64
    }

    fn remaining(&self) -> u64 {
        (self.bytes.len() - self.at) as u64
    }

    fn is_empty(&self) -> bool {
        self.at == self.bytes.len()
    }

    fn fault(&self, what: &str) -> Malformed {
        Malformed {
            offset: self.offset(),
            what: what.into(),
        }
    }

    fn fault_at_start(&self, what: &str) -> Malformed {
        Malformed {
            offset: self.base,
            what: what.into(),
        }
    }

    /// The next `n` bytes, as a cursor of their own.
    fn take(&mut self, n: u64, what: &str) -> Result<Cursor<'a>, Malformed> {
        if n > self.remaining() {
            return Err(Malformed {
                offset: self.offset(),
                what: format!("{what} of {n} bytes, but only {} remain", self.remaining()),
            });
        }
        let n = n as usize; // n <= remaining, which is a usize
        let part = Cursor::new(&self.bytes[self.at..self.at + n], self.offset());
        self.at += n;
        Ok(part)
    }

    fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N], Malformed> {
        let part = self.take(N as u64, what)?;
        let mut out = [0; N];
        out.copy_from_slice(part.bytes);
        Ok(out)
    }

    fn u8(&mut self, what: &str) -> Result<u8, Malformed> {
        Ok(self.array::<1>(what)?[0])
    }

    fn u16(&mut self, what: &str) -> Result<u16, Malformed> {
        Ok(u16::from_le_bytes(self.array(what)?))
    }

    fn u32(&mut self, what: &str) -> Result<u32, Malformed> {
        Ok(u32::from_le_bytes(self.array(what)?))
    }

    fn u64(&mut self, what: &str) -> Result<u64, Malformed> {
        Ok(u64::from_le_bytes(self.array(what)?))
    }

    /// One record: its opcode and its body.
    fn record(&mut self) -> Result<(u8, Cursor<'a>), Malformed> {
        let opcode = self.u8("record opcode")?;
        let length = self.u64("record length")?;
        if length > self.remaining() {
            return Err(Malformed {
                offset: self.offset() - 8,
                what: format!(
                    "record of opcode {opcode:#04x} says it is {length} bytes long, but only {} remain",
                    self.remaining()
                ),
            });
        }
        let body = self.take(length, "record")?;
        Ok((opcode, body))
    }

    fn prefixed32(&mut self, what: &str) -> Result<Cursor<'a>, Malformed> {
        let n = self.u32(what)?;
        self.take(u64::from(n), what)
    }

    fn prefixed64(&mut self, what: &str) -> Result<Cursor<'a>, Malformed> {
        let n = self.u64(what)?;
        self.take(n, what)
    }

    fn string(&mut self, what: &str) -> Result<&'a str, Malformed> {
        let part = self.prefixed32(what)?;
        std::str::from_utf8(part.bytes)
            .map_err(|_| part.fault_at_start(&format!("{what} is not UTF-8")))
    }

    fn map(&mut self, what: &str, entry: Entry) -> Result<(), Malformed> {
        let mut entries = self.prefixed32(what)?;
        while !entries.is_empty() {
            match entry {
                Entry::Strings => {
                    entries.string(what)?;
                    entries.string(what)?;
                }
                Entry::U16U64 => {
                    entries.u16(what)?;
                    entries.u64(what)?;
                }
            }
        }
        Ok(())
    }

    /// Checks that `length` bytes from `start` lie within the file.
    fn within(&self, start: u64, length: u64, file_len: u64, what: &str) -> Result<(), Malformed> {
        match start.checked_add(length) {
            Some(end) if end <= file_len => Ok(()),
            _ => Err(Malformed {
                offset: self.offset(),
                what: format!(
                    "{what} at byte {start} of {length} bytes lies outside the file of {file_len} bytes"
                ),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(records: &[u8]) -> Vec<u8> {
        let mut f = MAGIC.to_vec();
        f.extend_from_slice(records);
        // a footer with no summary
        f.push(op::FOOTER);
        f.extend_from_slice(&20u64.to_le_bytes());
        f.extend_from_slice(&[0; 20]);
        f.extend_from_slice(MAGIC);
        f
    }

    #[test]
    fn an_empty_file_with_its_footer_is_well_framed() {
        assert_eq!(check(&file(&[])), Ok(()));
    }

    #[test]
    fn a_length_past_the_end_is_named_with_its_offset() {
        let mut r = vec![op::ATTACHMENT];
        r.extend_from_slice(&u64::MAX.to_le_bytes());
        let e = check(&file(&r)).unwrap_err();
        assert_eq!(e.offset, 9);
        assert!(e.what.contains("record of opcode 0x09"), "{e}");
    }

    #[test]
    fn a_chunk_that_claims_more_than_it_holds_is_refused() {
        let mut body = Vec::new();
        body.extend_from_slice(&[0; 16]);
        body.extend_from_slice(&(1u64 << 32).to_le_bytes()); // uncompressed size
        body.extend_from_slice(&[0; 4]); // crc
        body.extend_from_slice(&0u32.to_le_bytes()); // compression ""
        body.extend_from_slice(&0u64.to_le_bytes()); // no records
        let mut r = vec![op::CHUNK];
        r.extend_from_slice(&(body.len() as u64).to_le_bytes());
        r.extend_from_slice(&body);
        let e = check(&file(&r)).unwrap_err();
        assert!(e.what.contains("says it holds 4294967296"), "{e}");
    }

    #[test]
    fn truncation_and_foreign_files_are_named() {
        let f = file(&[]);
        assert!(check(&f[..f.len() - 3])
            .unwrap_err()
            .what
            .contains("truncated"));
        assert!(check(b"PK\x03\x04 not mcap at all")
            .unwrap_err()
            .what
            .contains("not an MCAP"));
        assert!(check(&[]).is_err());
    }
}
