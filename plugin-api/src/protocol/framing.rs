//! How messages are delimited on a byte stream, without doing the I/O: [`Framing::encode`] frames
//! a message, a [`FrameDecoder`] is fed whatever bytes arrive and hands back whole messages.
//!
//! - `lines`: each message is one line of UTF-8 JSON ended by `\n` (blank lines are skipped; a
//!   last line without `\n` at the end of the stream is still a message);
//! - `length`: each message is a 4-byte little-endian length, then that many bytes.
//!
//! No message may be longer than the decoder's limit ([`MAX_MESSAGE_BYTES`] by default, 64 MiB):
//! a longer length prefix is refused before anything is allocated for it, and a line that grows
//! past the limit is refused as soon as it does, so a peer cannot make the other side allocate
//! without bound.

use serde::{Deserialize, Serialize};

/// The largest message either side accepts by default, bytes (64 MiB).
pub const MAX_MESSAGE_BYTES: usize = 64 << 20;

/// The longest answer the host accepts from an untrusted plugin (a process or a WebAssembly
/// component), bytes (1 MiB). Answers are small (a command, a planner's answer, whose text the
/// journal keeps to 16 KiB anyway); a longer one is refused as garbage is, so a plugin cannot
/// make the host hold tens of megabytes per call. Requests the host sends may be larger, up to
/// [`MAX_MESSAGE_BYTES`].
pub const MAX_RESPONSE_BYTES: usize = 1 << 20;

/// How messages are delimited on the pipes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Framing {
    /// One JSON document per line.
    #[default]
    Lines,
    /// A 4-byte little-endian length, then that many bytes of JSON.
    Length,
}

/// A message that cannot be framed or unframed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    /// A message longer than the limit.
    #[error("message of {length} bytes exceeds the limit of {limit} bytes")]
    TooLong {
        /// Its length (for a line: how much of it had arrived).
        length: usize,
        /// The limit.
        limit: usize,
    },
    /// A message cut off by the end of the stream.
    #[error("truncated message: {got} of {expected} bytes before the end of the stream")]
    Truncated {
        /// Bytes that arrived.
        got: usize,
        /// Bytes announced (for a length prefix: 4).
        expected: usize,
    },
    /// A line message with a newline inside.
    #[error("a message in `lines` framing cannot contain a newline")]
    Newline,
}

impl Framing {
    /// `lines` or `length`.
    pub const fn as_str(self) -> &'static str {
        match self {
            Framing::Lines => "lines",
            Framing::Length => "length",
        }
    }

    /// The framing named `name`, if any.
    pub fn from_name(name: &str) -> Option<Framing> {
        [Framing::Lines, Framing::Length]
            .into_iter()
            .find(|f| f.as_str() == name)
    }

    /// The bytes that carry `message` (at most [`MAX_MESSAGE_BYTES`] long).
    pub fn encode(self, message: &[u8]) -> Result<Vec<u8>, FrameError> {
        if message.len() > MAX_MESSAGE_BYTES {
            return Err(FrameError::TooLong {
                length: message.len(),
                limit: MAX_MESSAGE_BYTES,
            });
        }
        let mut framed = Vec::with_capacity(message.len() + 4);
        match self {
            Framing::Lines => {
                if message.contains(&b'\n') {
                    return Err(FrameError::Newline);
                }
                framed.extend_from_slice(message);
                framed.push(b'\n');
            }
            Framing::Length => {
                let length = u32::try_from(message.len()).map_err(|_| FrameError::TooLong {
                    length: message.len(),
                    limit: MAX_MESSAGE_BYTES,
                })?;
                framed.extend_from_slice(&length.to_le_bytes());
                framed.extend_from_slice(message);
            }
        }
        Ok(framed)
    }
}

/// Splits a byte stream into messages: [`push`](FrameDecoder::push) what arrives, take whole
/// messages with [`next_frame`](FrameDecoder::next_frame), and at the end of the stream call
/// [`finish`](FrameDecoder::finish).
#[derive(Debug, Clone)]
pub struct FrameDecoder {
    framing: Framing,
    limit: usize,
    buffer: Vec<u8>,
    /// Bytes of `buffer` already searched for a newline.
    scanned: usize,
}

impl FrameDecoder {
    /// A decoder with the default limit ([`MAX_MESSAGE_BYTES`]).
    pub fn new(framing: Framing) -> FrameDecoder {
        FrameDecoder::with_limit(framing, MAX_MESSAGE_BYTES)
    }

    /// A decoder refusing messages longer than `limit` bytes.
    pub fn with_limit(framing: Framing, limit: usize) -> FrameDecoder {
        FrameDecoder {
            framing,
            limit,
            buffer: Vec::new(),
            scanned: 0,
        }
    }

    /// Appends bytes that arrived.
    pub fn push(&mut self, bytes: &[u8]) {
        self.buffer.extend_from_slice(bytes);
    }

    /// Bytes received and not yet handed out.
    pub fn buffered(&self) -> usize {
        self.buffer.len()
    }

    /// The next whole message, `None` until one has arrived.
    pub fn next_frame(&mut self) -> Result<Option<Vec<u8>>, FrameError> {
        match self.framing {
            Framing::Lines => self.next_line(),
            Framing::Length => self.next_prefixed(),
        }
    }

    fn next_line(&mut self) -> Result<Option<Vec<u8>>, FrameError> {
        loop {
            let Some(offset) = self.buffer[self.scanned..].iter().position(|&b| b == b'\n') else {
                self.scanned = self.buffer.len();
                if self.buffer.len() > self.limit {
                    return Err(FrameError::TooLong {
                        length: self.buffer.len(),
                        limit: self.limit,
                    });
                }
                return Ok(None);
            };
            let end = self.scanned + offset;
            let mut line: Vec<u8> = self.buffer.drain(..=end).collect();
            self.scanned = 0;
            line.pop();
            if line.len() > self.limit {
                return Err(FrameError::TooLong {
                    length: line.len(),
                    limit: self.limit,
                });
            }
            if !line.iter().all(u8::is_ascii_whitespace) {
                return Ok(Some(line));
            }
        }
    }

    fn next_prefixed(&mut self) -> Result<Option<Vec<u8>>, FrameError> {
        let Some(prefix) = self.buffer.first_chunk::<4>() else {
            return Ok(None);
        };
        let length = u32::from_le_bytes(*prefix) as usize;
        if length > self.limit {
            return Err(FrameError::TooLong {
                length,
                limit: self.limit,
            });
        }
        if self.buffer.len() < 4 + length {
            return Ok(None);
        }
        let message = self.buffer[4..4 + length].to_vec();
        self.buffer.drain(..4 + length);
        Ok(Some(message))
    }

    /// At the end of the stream: the last message (a final line without its newline), or an
    /// error for a message cut short.
    pub fn finish(&mut self) -> Result<Option<Vec<u8>>, FrameError> {
        if let Some(message) = self.next_frame()? {
            return Ok(Some(message));
        }
        let rest = std::mem::take(&mut self.buffer);
        self.scanned = 0;
        match self.framing {
            Framing::Lines if rest.iter().all(u8::is_ascii_whitespace) => Ok(None),
            Framing::Lines => Ok(Some(rest)),
            Framing::Length if rest.is_empty() => Ok(None),
            Framing::Length => {
                let expected = match rest.first_chunk::<4>() {
                    Some(prefix) => 4 + u32::from_le_bytes(*prefix) as usize,
                    None => 4,
                };
                Err(FrameError::Truncated {
                    got: rest.len(),
                    expected,
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decode_all(
        framing: Framing,
        bytes: &[u8],
        chunk: usize,
    ) -> Result<Vec<Vec<u8>>, FrameError> {
        let mut decoder = FrameDecoder::new(framing);
        let mut frames = Vec::new();
        for piece in bytes.chunks(chunk.max(1)) {
            decoder.push(piece);
            while let Some(frame) = decoder.next_frame()? {
                frames.push(frame);
            }
        }
        frames.extend(decoder.finish()?);
        Ok(frames)
    }

    #[test]
    fn both_framings_round_trip_in_any_chunking() {
        let messages: [&[u8]; 3] = [
            br#"{"id":1,"result":null}"#,
            b"{}",
            "{\"t\":\"ünï\"}".as_bytes(),
        ];
        for framing in [Framing::Lines, Framing::Length] {
            let mut stream = Vec::new();
            for message in messages {
                stream.extend(framing.encode(message).expect("frames"));
            }
            for chunk in [1, 3, 7, 1000] {
                let frames = decode_all(framing, &stream, chunk).expect("decodes");
                assert_eq!(
                    frames,
                    messages.map(<[u8]>::to_vec),
                    "{framing:?} in chunks of {chunk}"
                );
            }
        }
    }

    #[test]
    fn lines_skip_blank_lines_and_keep_an_unterminated_last_line() {
        let frames = decode_all(Framing::Lines, b"\n{\"a\":1}\r\n  \n{\"b\":2}", 4).expect("ok");
        assert_eq!(frames, vec![b"{\"a\":1}\r".to_vec(), b"{\"b\":2}".to_vec()]);
        assert_eq!(
            decode_all(Framing::Lines, b"\n \n", 1).expect("ok"),
            Vec::<Vec<u8>>::new()
        );
        assert_eq!(Framing::Lines.encode(b"a\nb"), Err(FrameError::Newline));
    }

    #[test]
    fn an_oversized_length_prefix_is_refused_before_allocating() {
        let mut decoder = FrameDecoder::with_limit(Framing::Length, 16);
        decoder.push(&u32::MAX.to_le_bytes());
        assert_eq!(
            decoder.next_frame(),
            Err(FrameError::TooLong {
                length: u32::MAX as usize,
                limit: 16
            })
        );
        assert!(
            decoder.buffered() <= 4,
            "nothing was reserved for the message"
        );
        let mut exact = FrameDecoder::with_limit(Framing::Length, 3);
        exact.push(&[3, 0, 0, 0, b'a', b'b', b'c']);
        assert_eq!(exact.next_frame(), Ok(Some(b"abc".to_vec())));
    }

    #[test]
    fn an_endless_line_is_refused_once_it_passes_the_limit() {
        let mut decoder = FrameDecoder::with_limit(Framing::Lines, 8);
        decoder.push(b"12345678");
        assert_eq!(decoder.next_frame(), Ok(None));
        decoder.push(b"9");
        assert!(matches!(
            decoder.next_frame(),
            Err(FrameError::TooLong { length: 9, .. })
        ));
        let mut decoder = FrameDecoder::with_limit(Framing::Lines, 8);
        decoder.push(b"123456789\n");
        assert!(decoder.next_frame().is_err());
    }

    #[test]
    fn a_truncated_stream_is_an_error() {
        assert_eq!(
            decode_all(Framing::Length, &[9, 0, 0, 0, b'{'], 2),
            Err(FrameError::Truncated {
                got: 5,
                expected: 13
            })
        );
        assert_eq!(
            decode_all(Framing::Length, &[9, 0], 2),
            Err(FrameError::Truncated {
                got: 2,
                expected: 4
            })
        );
        assert_eq!(decode_all(Framing::Length, b"", 2), Ok(Vec::new()));
    }

    #[test]
    fn framings_have_names() {
        for framing in [Framing::Lines, Framing::Length] {
            assert_eq!(Framing::from_name(framing.as_str()), Some(framing));
        }
        assert_eq!(Framing::from_name("json"), None);
        assert_eq!(Framing::default(), Framing::Lines);
    }
}
