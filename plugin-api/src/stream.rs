//! Framed messages over byte streams (pipes, stdin/stdout): the thin I/O around
//! [`crate::protocol::framing`], shared by the host's process transport and [`crate::serve`].

use crate::protocol::{FrameDecoder, FrameError, Framing};
use std::io::{Read, Write};

/// Why a message could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum StreamError {
    /// The stream failed.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// The bytes are not a message.
    #[error(transparent)]
    Frame(#[from] FrameError),
}

/// Reads whole messages from a byte stream.
#[derive(Debug)]
pub struct FrameReader<R> {
    reader: R,
    decoder: FrameDecoder,
    chunk: Box<[u8]>,
    ended: bool,
}

impl<R: Read> FrameReader<R> {
    /// Reads `framing`-delimited messages of at most the default size from `reader`.
    pub fn new(reader: R, framing: Framing) -> FrameReader<R> {
        FrameReader::with_decoder(reader, FrameDecoder::new(framing))
    }

    /// Reads messages from `reader` with `decoder` (and its limit).
    pub fn with_decoder(reader: R, decoder: FrameDecoder) -> FrameReader<R> {
        FrameReader {
            reader,
            decoder,
            chunk: vec![0; 64 << 10].into_boxed_slice(),
            ended: false,
        }
    }

    /// The next message; `None` at the end of the stream.
    pub fn read_frame(&mut self) -> Result<Option<Vec<u8>>, StreamError> {
        loop {
            if let Some(frame) = self.decoder.next_frame()? {
                return Ok(Some(frame));
            }
            if self.ended {
                return Ok(None);
            }
            let read = match self.reader.read(&mut self.chunk) {
                Ok(read) => read,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(e.into()),
            };
            if read == 0 {
                self.ended = true;
                return Ok(self.decoder.finish()?);
            }
            self.decoder.push(&self.chunk[..read]);
        }
    }
}

/// Writes one message, framed, and flushes.
pub fn write_frame(
    writer: &mut impl Write,
    framing: Framing,
    message: &[u8],
) -> Result<(), StreamError> {
    writer.write_all(&framing.encode(message)?)?;
    writer.flush()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_survive_a_stream_in_both_framings() {
        for framing in [Framing::Lines, Framing::Length] {
            let mut bytes = Vec::new();
            write_frame(&mut bytes, framing, br#"{"id":1,"result":null}"#).expect("write");
            write_frame(&mut bytes, framing, br#"{"id":2}"#).expect("write");
            let mut reader = FrameReader::new(&bytes[..], framing);
            let first = reader.read_frame().expect("read").expect("one");
            assert_eq!(first, br#"{"id":1,"result":null}"#);
            let second = reader.read_frame().expect("read").expect("two");
            assert_eq!(second, br#"{"id":2}"#);
            assert!(reader.read_frame().expect("read").is_none());
            assert!(reader.read_frame().expect("read").is_none());
        }
    }

    #[test]
    fn a_truncated_stream_and_an_oversized_message_are_errors() {
        let mut short = FrameReader::new(&[9u8, 0, 0, 0, b'{'][..], Framing::Length);
        assert!(matches!(short.read_frame(), Err(StreamError::Frame(_))));
        let huge = [0xffu8, 0xff, 0xff, 0x7f];
        let mut reader = FrameReader::new(&huge[..], Framing::Length);
        assert!(matches!(
            reader.read_frame(),
            Err(StreamError::Frame(FrameError::TooLong { .. }))
        ));
    }
}
