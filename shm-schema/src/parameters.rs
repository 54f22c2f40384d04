//! `usmctl set` and `get` on the wire: a request of `key=value` text (empty
//! to only read), and a reply that says whether it was taken and carries
//! the values in force as JSON, or the words of what was wrong.

use iceoryx2::prelude::ZeroCopySend;

use crate::command::ReplyStatus;

/// Bytes of `key=value` text a request can carry.
pub const PARAMETER_TEXT_CAPACITY: usize = 512;

/// Bytes of JSON (or words) a reply can carry.
pub const PARAMETER_REPLY_CAPACITY: usize = 2048;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[repr(C)]
#[type_name("usm.v6.ParameterRequest")]
pub struct ParameterRequest {
    /// `kp=4 velocity=80deg/s …`, UTF-8, `len` bytes; none to only read.
    pub text: [u8; PARAMETER_TEXT_CAPACITY],
    pub len: u32,
    pub schema_version: u32,
}

impl ParameterRequest {
    /// None if `text` does not fit.
    pub fn new(text: &str) -> Option<ParameterRequest> {
        let bytes = text.as_bytes();
        let mut request = ParameterRequest {
            text: [0; PARAMETER_TEXT_CAPACITY],
            len: u32::try_from(bytes.len()).ok()?,
            schema_version: crate::SCHEMA_VERSION,
        };
        request.text.get_mut(..bytes.len())?.copy_from_slice(bytes);
        Some(request)
    }

    /// The text; bytes past the capacity or not UTF-8 read as a replacement.
    pub fn text(&self) -> String {
        let len = (self.len as usize).min(PARAMETER_TEXT_CAPACITY);
        String::from_utf8_lossy(&self.text[..len]).into_owned()
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[repr(C)]
#[type_name("usm.v6.ParameterReply")]
pub struct ParameterReply {
    /// The loop reports this id in `StateSample::last_command_id` once it
    /// has applied the change; 0 when nothing was to change or refused.
    pub command_id: u64,
    /// Accepted: the values in force once applied, as JSON. Rejected: why.
    pub text: [u8; PARAMETER_REPLY_CAPACITY],
    pub len: u32,
    /// [`ReplyStatus`] code.
    pub status: u32,
    pub schema_version: u32,
    pub reserved: u32,
}

impl ParameterReply {
    fn with(status: ReplyStatus, command_id: u64, text: &str) -> ParameterReply {
        let mut reply = ParameterReply {
            command_id,
            text: [0; PARAMETER_REPLY_CAPACITY],
            len: 0,
            status: status.code(),
            schema_version: crate::SCHEMA_VERSION,
            reserved: 0,
        };
        // Cut at a character boundary if it does not fit (it always does:
        // the values' JSON and the error words are far shorter).
        let mut end = text.len().min(PARAMETER_REPLY_CAPACITY);
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        reply.text[..end].copy_from_slice(&text.as_bytes()[..end]);
        reply.len = end as u32;
        reply
    }

    pub fn accepted(command_id: u64, values_json: &str) -> ParameterReply {
        ParameterReply::with(ReplyStatus::Accepted, command_id, values_json)
    }

    pub fn rejected(words: &str) -> ParameterReply {
        ParameterReply::with(ReplyStatus::Rejected, 0, words)
    }

    pub fn is_accepted(&self) -> bool {
        self.status == ReplyStatus::Accepted.code()
    }

    pub fn text(&self) -> String {
        let len = (self.len as usize).min(PARAMETER_REPLY_CAPACITY);
        String::from_utf8_lossy(&self.text[..len]).into_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texts_round_trip_and_overlong_ones_do_not_fit() {
        let request = ParameterRequest::new("kp=4 velocity=80deg/s").unwrap();
        assert_eq!(request.text(), "kp=4 velocity=80deg/s");
        assert!(ParameterRequest::new(&"k".repeat(PARAMETER_TEXT_CAPACITY + 1)).is_none());
        let reply = ParameterReply::rejected("in [controller]: kp = -1 is not accepted");
        assert!(!reply.is_accepted());
        assert_eq!(reply.text(), "in [controller]: kp = -1 is not accepted");
        let long = ParameterReply::accepted(3, &"é".repeat(PARAMETER_REPLY_CAPACITY));
        assert!(long.is_accepted() && long.text().chars().all(|c| c == 'é'));
    }
}
