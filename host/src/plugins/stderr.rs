//! A process plugin's stderr, read in bounded memory: each complete line goes to the log
//! (cut at [`LOG_LINE_BYTES`]), and the last [`STDERR_TAIL_BYTES`] are kept so an error can
//! show how the plugin ended. A plugin writing megabytes without a newline costs the host no
//! more than these two buffers.

use std::collections::VecDeque;
use std::io::Read;
use std::sync::mpsc::{Receiver, channel};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

/// How many of the last stderr bytes are kept per running plugin process.
pub const STDERR_TAIL_BYTES: usize = 8 * 1024;

/// The longest stderr line logged whole; a longer one is logged cut, with the count of bytes
/// left out.
pub const LOG_LINE_BYTES: usize = 4 * 1024;

/// How much of the tail an error message shows.
const SHOWN_TAIL_BYTES: usize = 2 * 1024;

/// The last bytes written, at most a fixed number.
#[derive(Debug)]
struct Ring {
    bytes: VecDeque<u8>,
    capacity: usize,
}

impl Ring {
    fn new(capacity: usize) -> Ring {
        Ring {
            bytes: VecDeque::with_capacity(capacity),
            capacity,
        }
    }

    fn push(&mut self, chunk: &[u8]) {
        let chunk = &chunk[chunk.len().saturating_sub(self.capacity)..];
        let overflow = (self.bytes.len() + chunk.len()).saturating_sub(self.capacity);
        self.bytes.drain(..overflow);
        self.bytes.extend(chunk);
    }

    fn last(&self, count: usize) -> Vec<u8> {
        let skip = self.bytes.len().saturating_sub(count);
        self.bytes.iter().skip(skip).copied().collect()
    }
}

/// Splits stderr into log lines, each at most [`LOG_LINE_BYTES`].
#[derive(Debug, Default)]
struct LineSplitter {
    line: Vec<u8>,
    /// Bytes of the current line not kept (past the cut).
    dropped: usize,
}

impl LineSplitter {
    /// Feeds a chunk, calling `emit` with each finished line and how many bytes it lost.
    fn feed(&mut self, chunk: &[u8], emit: &mut impl FnMut(&[u8], usize)) {
        for piece in chunk.split_inclusive(|&b| b == b'\n') {
            let (text, ends) = match piece.strip_suffix(b"\n") {
                Some(text) => (text, true),
                None => (piece, false),
            };
            let room = LOG_LINE_BYTES - self.line.len();
            let kept = text.len().min(room);
            self.line.extend_from_slice(&text[..kept]);
            self.dropped += text.len() - kept;
            if ends {
                self.finish(emit);
            }
        }
    }

    fn finish(&mut self, emit: &mut impl FnMut(&[u8], usize)) {
        if !self.line.is_empty() || self.dropped > 0 {
            emit(&self.line, self.dropped);
        }
        self.line.clear();
        self.dropped = 0;
    }
}

/// The stderr of one plugin process, read by a thread of its own.
#[derive(Debug)]
pub(crate) struct StderrTail {
    ring: Arc<Mutex<Ring>>,
    closed: Receiver<()>,
}

impl StderrTail {
    /// Starts reading `stderr` of the plugin `name`.
    pub(crate) fn read(stderr: impl Read + Send + 'static, name: String) -> StderrTail {
        let ring = Arc::new(Mutex::new(Ring::new(STDERR_TAIL_BYTES)));
        let (done, closed) = channel();
        let shared = Arc::clone(&ring);
        std::thread::spawn(move || {
            drain(stderr, &name, &shared);
            let _ = done.send(());
        });
        StderrTail { ring, closed }
    }

    /// The end of what the plugin wrote, waiting up to `wait` for its stderr to close (a
    /// process that just died may still have bytes in the pipe); empty when it wrote nothing.
    pub(crate) fn ending(&self, wait: Duration) -> String {
        let _ = self.closed.recv_timeout(wait);
        let bytes = self
            .ring
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .last(SHOWN_TAIL_BYTES);
        String::from_utf8_lossy(&bytes).trim().to_string()
    }
}

/// Reads `stderr` to its end: lines to the log, every byte through the ring.
fn drain(mut stderr: impl Read, name: &str, ring: &Mutex<Ring>) {
    let mut buffer = [0u8; 4096];
    let mut lines = LineSplitter::default();
    let mut log = |line: &[u8], dropped: usize| {
        let text = String::from_utf8_lossy(line);
        if dropped == 0 {
            tracing::info!(plugin = %name, "{text}");
        } else {
            tracing::info!(plugin = %name, "{text}… ({dropped} more bytes)");
        }
    };
    loop {
        let count = match stderr.read(&mut buffer) {
            Ok(0) | Err(_) => break,
            Ok(count) => count,
        };
        let chunk = &buffer[..count];
        ring.lock()
            .unwrap_or_else(PoisonError::into_inner)
            .push(chunk);
        lines.feed(chunk, &mut log);
    }
    lines.finish(&mut log);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ring_keeps_only_the_last_bytes() {
        let mut ring = Ring::new(4);
        ring.push(b"ab");
        ring.push(b"cde");
        assert_eq!(ring.last(10), b"bcde");
        ring.push(b"0123456789");
        assert_eq!(ring.last(10), b"6789");
        assert_eq!(ring.last(2), b"89");
    }

    #[test]
    fn lines_are_split_across_chunks_and_cut_when_long() {
        let mut splitter = LineSplitter::default();
        let mut lines = Vec::new();
        let mut emit = |line: &[u8], dropped: usize| lines.push((line.to_vec(), dropped));
        splitter.feed(b"one\ntw", &mut emit);
        splitter.feed(b"o\n", &mut emit);
        splitter.feed(&vec![b'x'; LOG_LINE_BYTES + 10], &mut emit);
        splitter.feed(b"x\nlast", &mut emit);
        splitter.finish(&mut emit);
        assert_eq!(lines.len(), 4);
        assert_eq!(lines[0], (b"one".to_vec(), 0));
        assert_eq!(lines[1], (b"two".to_vec(), 0));
        assert_eq!(lines[2].0.len(), LOG_LINE_BYTES);
        assert_eq!(lines[2].1, 11);
        assert_eq!(lines[3], (b"last".to_vec(), 0));
    }

    #[test]
    fn a_flood_without_newlines_is_kept_in_bounded_memory() {
        let flood = std::io::repeat(b'z').take(50 * 1024 * 1024);
        let tail = StderrTail::read(flood, "flood".to_string());
        let ending = tail.ending(Duration::from_secs(30));
        assert_eq!(ending.len(), SHOWN_TAIL_BYTES);
        let ring = tail.ring.lock().expect("ring");
        assert_eq!(ring.bytes.len(), STDERR_TAIL_BYTES);
        assert!(ring.bytes.capacity() < 2 * STDERR_TAIL_BYTES);
    }
}
