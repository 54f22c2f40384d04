//! The records of an MCAP file that a usm recording needs (metadata,
//! channels, messages), chunks unpacked, read so that damaged lengths
//! cannot make the reader allocate what they claim. Both holes were found
//! by fuzzing mcap 0.26: its `MessageStream` sets no record-length limit
//! inside chunks, and its record parser reserves a string's stated length
//! before reading it; either made the process abort on a damaged file.

use mcap::McapResult;
use mcap::records::{Record, op};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

/// Longest record accepted. usm writes messages of a few KiB in 1 MiB chunks.
pub const MAX_RECORD_BYTES: usize = 16 * 1024 * 1024;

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

impl Cursor<'_> {
    fn skip(&mut self, len: usize) -> bool {
        match self.0.get(len..) {
            Some(rest) => {
                self.0 = rest;
                true
            }
            None => false,
        }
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
