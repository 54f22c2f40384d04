//! The records of an MCAP file that a usm recording needs (metadata,
//! channels, messages), chunks unpacked, read so that damaged lengths
//! cannot make the reader allocate what they claim. Both holes were found
//! by fuzzing mcap 0.26: its `MessageStream` sets no record-length limit
//! inside chunks, its record parser reserves a string's stated length
//! before reading it, and an uncompressed chunk whose records overrun it
//! makes its reader panic on an underflow. So the file's structure is
//! walked here first ([`valid_prefix`]) and mcap only ever sees a prefix
//! whose every length fits.

use mcap::McapResult;
use mcap::records::{Record, op};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

/// Longest record accepted. usm writes messages of a few KiB in 1 MiB chunks.
pub const MAX_RECORD_BYTES: usize = 16 * 1024 * 1024;

/// Largest uncompressed chunk accepted (the writer makes 1 MiB chunks).
const MAX_CHUNK_BYTES: u64 = 64 * 1024 * 1024;

const MAGIC_LEN: usize = 8;
/// Opcode (1 byte) and record length (8 bytes).
const RECORD_HEADER_LEN: usize = 9;

/// How much of `bytes` is sound: the length of the magic and the whole
/// records from the start whose lengths (and those inside chunks) fit;
/// `complete` when that is the whole file up to and including the footer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Prefix {
    pub len: usize,
    pub complete: bool,
}

pub fn valid_prefix(bytes: &[u8]) -> Prefix {
    let mut at = MAGIC_LEN.min(bytes.len());
    loop {
        let Some((opcode, body, next)) = record_at(bytes, at) else {
            return Prefix {
                len: at,
                complete: false,
            };
        };
        if opcode == op::CHUNK && !chunk_fits(body) {
            return Prefix {
                len: at,
                complete: false,
            };
        }
        if opcode == op::FOOTER {
            let complete = bytes.len() == next + MAGIC_LEN;
            return Prefix {
                len: bytes.len().min(next + MAGIC_LEN),
                complete,
            };
        }
        at = next;
    }
}

/// The record at `at`: opcode, body, and where the next one starts.
fn record_at(bytes: &[u8], at: usize) -> Option<(u8, &[u8], usize)> {
    let header = bytes.get(at..at.checked_add(RECORD_HEADER_LEN)?)?;
    let len = usize::try_from(u64::from_le_bytes(header[1..].try_into().ok()?)).ok()?;
    if len > MAX_RECORD_BYTES.max(MAX_CHUNK_BYTES as usize) {
        return None;
    }
    let start = at + RECORD_HEADER_LEN;
    let end = start.checked_add(len)?;
    Some((header[0], bytes.get(start..end)?, end))
}

/// A chunk whose header and records are what they claim: the compression
/// one usm can read, sizes within limits, and for an uncompressed chunk
/// records that fill it exactly.
fn chunk_fits(body: &[u8]) -> bool {
    let mut cursor = Cursor(body);
    let Some(uncompressed) = cursor.skip(16).then(|| cursor.u64()).flatten() else {
        return false;
    };
    let compression = match cursor.skip(4).then(|| cursor.string_bytes()).flatten() {
        Some(name) => name,
        None => return false,
    };
    let Some(compressed) = cursor.u64() else {
        return false;
    };
    let records = cursor.0;
    if compressed != records.len() as u64 || uncompressed > MAX_CHUNK_BYTES {
        return false;
    }
    match compression {
        b"" => {
            if uncompressed != compressed {
                return false;
            }
            let mut at = 0;
            while at < records.len() {
                match record_at(records, at) {
                    Some((_, _, next)) => at = next,
                    None => return false,
                }
            }
            true
        }
        b"zstd" | b"lz4" => true,
        _ => false,
    }
}

pub struct BoundedRecords<'a> {
    reader: LinearReader,
    buf: &'a [u8],
}

impl<'a> BoundedRecords<'a> {
    /// Every record of `buf`, a whole file; `lenient` accepts a missing end.
    pub fn new(buf: &'a [u8], lenient: bool) -> BoundedRecords<'a> {
        let options = LinearReaderOptions::default()
            .with_record_length_limit(MAX_RECORD_BYTES)
            .with_skip_end_magic(lenient)
            .with_validate_chunk_crcs(true);
        BoundedRecords {
            reader: LinearReader::new_with_options(options),
            buf,
        }
    }
}

impl Iterator for BoundedRecords<'_> {
    type Item = McapResult<Record<'static>>;

    fn next(&mut self) -> Option<Self::Item> {
        while let Some(event) = self.reader.next_event() {
            match event {
                Ok(LinearReadEvent::ReadRequest(need)) => {
                    let len = need.min(self.buf.len());
                    self.reader.insert(len).copy_from_slice(&self.buf[..len]);
                    self.reader.notify_read(len);
                    self.buf = &self.buf[len..];
                }
                Ok(LinearReadEvent::Record { data, opcode }) => {
                    let wanted = matches!(opcode, op::METADATA | op::CHANNEL | op::MESSAGE);
                    if !wanted {
                        continue;
                    }
                    if !lengths_fit(opcode, data) {
                        return Some(Err(mcap::McapError::UnexpectedEof));
                    }
                    return Some(mcap::parse_record(opcode, data).map(Record::into_owned));
                }
                Err(error) => return Some(Err(error)),
            }
        }
        None
    }
}

/// Whether every length prefix inside a metadata or channel record stays
/// within the record (messages hold no lengths of their own).
fn lengths_fit(opcode: u8, data: &[u8]) -> bool {
    let mut body = Cursor(data);
    match opcode {
        op::METADATA => body.string() && body.map() && body.0.is_empty(),
        op::CHANNEL => body.skip(4) && body.string() && body.string() && body.map(),
        _ => true,
    }
}

/// Walks MCAP's length-prefixed fields without allocating.
struct Cursor<'a>(&'a [u8]);

impl<'a> Cursor<'a> {
    fn skip(&mut self, len: usize) -> bool {
        match self.0.get(len..) {
            Some(rest) => {
                self.0 = rest;
                true
            }
            None => false,
        }
    }

    fn u64(&mut self) -> Option<u64> {
        let bytes: [u8; 8] = self.0.get(..8)?.try_into().ok()?;
        self.0 = &self.0[8..];
        Some(u64::from_le_bytes(bytes))
    }

    /// The bytes of a string (u32 length, then the bytes).
    fn string_bytes(&mut self) -> Option<&'a [u8]> {
        let len = self.length()?;
        let data: &'a [u8] = self.0;
        let bytes = data.get(..len)?;
        self.0 = &data[len..];
        Some(bytes)
    }

    fn length(&mut self) -> Option<usize> {
        let bytes: [u8; 4] = self.0.get(..4)?.try_into().ok()?;
        self.0 = &self.0[4..];
        usize::try_from(u32::from_le_bytes(bytes)).ok()
    }

    /// A string: u32 length, then that many bytes.
    fn string(&mut self) -> bool {
        self.length().is_some_and(|len| self.skip(len))
    }

    /// A map: u32 byte length, then (string, string) pairs filling it exactly.
    fn map(&mut self) -> bool {
        let Some(len) = self.length() else {
            return false;
        };
        let Some(entries) = self.0.get(..len) else {
            return false;
        };
        self.0 = &self.0[len..];
        let mut inner = Cursor(entries);
        while !inner.0.is_empty() {
            if !(inner.string() && inner.string()) {
                return false;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn string(text: &str) -> Vec<u8> {
        let mut out = (text.len() as u32).to_le_bytes().to_vec();
        out.extend_from_slice(text.as_bytes());
        out
    }

    #[test]
    fn lengths_inside_records_are_checked() {
        let mut entries = string("k");
        entries.extend(string("v"));
        let mut metadata = string("usm.start");
        metadata.extend((entries.len() as u32).to_le_bytes());
        metadata.extend(&entries);
        assert!(lengths_fit(op::METADATA, &metadata));
        // A string that claims more than there is.
        let mut lying = metadata.clone();
        lying[0..4].copy_from_slice(&0x7000_0000u32.to_le_bytes());
        assert!(!lengths_fit(op::METADATA, &lying));
        assert!(!lengths_fit(op::METADATA, &metadata[..metadata.len() - 1]));
        let mut channel = vec![1, 0, 0, 0];
        channel.extend(string("/usm/state"));
        channel.extend(string("json"));
        channel.extend(0u32.to_le_bytes());
        assert!(lengths_fit(op::CHANNEL, &channel));
        assert!(!lengths_fit(op::CHANNEL, &channel[..6]));
    }
}
