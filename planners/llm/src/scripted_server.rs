//! Test support: an HTTP server on 127.0.0.1 answering a queue of canned responses and
//! recording the requests it got, plus sample requests.

use homie_plugin_api::{HistoryEntry, Observation, PlanRequest, Prompt};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long the server waits for the next connection before it stops.
const IDLE: Duration = Duration::from_millis(1500);

/// One canned answer.
#[derive(Debug, Clone)]
pub(crate) struct Canned {
    pub status: u16,
    pub headers: Vec<(String, String)>,
    pub body: String,
    /// Waited after reading the request, before answering.
    pub delay: Duration,
}

impl Canned {
    /// `status` with `body`.
    pub(crate) fn new(status: u16, body: impl Into<String>) -> Canned {
        Canned {
            status,
            headers: Vec::new(),
            body: body.into(),
            delay: Duration::ZERO,
        }
    }

    /// A 200 chat completion answering `text` (finish reason `stop`, 12 + 5 tokens).
    pub(crate) fn answer(text: &str) -> Canned {
        Canned::new(200, completion(text, "stop"))
    }

    /// With one more header.
    pub(crate) fn header(mut self, name: &str, value: &str) -> Canned {
        self.headers.push((name.into(), value.into()));
        self
    }

    /// Answering after `seconds`.
    pub(crate) fn delayed(mut self, seconds: f64) -> Canned {
        self.delay = Duration::from_secs_f64(seconds);
        self
    }
}

/// A chat-completions body with `content` and `finish_reason`.
pub(crate) fn completion(content: &str, finish_reason: &str) -> String {
    serde_json::json!({
        "id": "cmpl-1",
        "object": "chat.completion",
        "choices": [{
            "index": 0,
            "message": {"role": "assistant", "content": content},
            "finish_reason": finish_reason,
        }],
        "usage": {"prompt_tokens": 12, "completion_tokens": 5, "total_tokens": 17},
    })
    .to_string()
}

/// A request as the server received it.
#[derive(Debug, Clone)]
pub(crate) struct Recorded {
    pub method: String,
    pub path: String,
    /// Header names lower-cased.
    pub headers: Vec<(String, String)>,
    pub body: String,
}

impl Recorded {
    /// The value of header `name` (lower-case).
    pub(crate) fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }

    /// The body as JSON.
    pub(crate) fn json(&self) -> serde_json::Value {
        serde_json::from_str(&self.body).expect("request body is JSON")
    }
}

/// The server; [`ScriptedServer::finish`] waits for it to serve its queue.
pub(crate) struct ScriptedServer {
    port: u16,
    requests: Arc<Mutex<Vec<Recorded>>>,
    thread: Option<JoinHandle<()>>,
}

impl ScriptedServer {
    /// Starts serving `queue`, one response per connection, in order.
    pub(crate) fn start(queue: Vec<Canned>) -> ScriptedServer {
        let listener = TcpListener::bind("127.0.0.1:0").expect("binds");
        let port = listener.local_addr().expect("address").port();
        listener.set_nonblocking(true).expect("nonblocking");
        let requests = Arc::new(Mutex::new(Vec::new()));
        let recorded = Arc::clone(&requests);
        let thread = std::thread::spawn(move || {
            let mut handlers = Vec::new();
            let mut queue = queue.into_iter();
            let mut idle_since = Instant::now();
            let mut next = queue.next();
            while let Some(canned) = next.take() {
                match listener.accept() {
                    Ok((stream, _)) => {
                        let recorded = Arc::clone(&recorded);
                        handlers.push(std::thread::spawn(move || {
                            serve(stream, &canned, &recorded)
                        }));
                        next = queue.next();
                        idle_since = Instant::now();
                    }
                    Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                        if idle_since.elapsed() > IDLE {
                            break;
                        }
                        next = Some(canned);
                        std::thread::sleep(Duration::from_millis(2));
                    }
                    Err(e) => panic!("accept: {e}"),
                }
            }
            for handler in handlers {
                let _ = handler.join();
            }
        });
        ScriptedServer {
            port,
            requests,
            thread: Some(thread),
        }
    }

    /// `http://127.0.0.1:<port>/v1`.
    pub(crate) fn base_url(&self) -> String {
        format!("http://127.0.0.1:{}/v1", self.port)
    }

    /// The requests received so far.
    pub(crate) fn requests(&self) -> Vec<Recorded> {
        self.requests.lock().expect("lock").clone()
    }

    /// Waits until the queue is served (or the server idled out) and returns every request.
    pub(crate) fn finish(mut self) -> Vec<Recorded> {
        if let Some(thread) = self.thread.take() {
            thread.join().expect("server thread");
        }
        self.requests()
    }
}

/// Reads one request from `stream`, records it, waits, answers.
fn serve(stream: TcpStream, canned: &Canned, recorded: &Mutex<Vec<Recorded>>) {
    stream.set_nonblocking(false).expect("blocking");
    stream
        .set_read_timeout(Some(Duration::from_secs(5)))
        .expect("timeout");
    let mut reader = BufReader::new(stream);
    let mut line = String::new();
    if reader.read_line(&mut line).is_err() {
        return;
    }
    let mut parts = line.split_whitespace();
    let method = parts.next().unwrap_or_default().to_string();
    let path = parts.next().unwrap_or_default().to_string();
    let mut headers = Vec::new();
    loop {
        let mut header = String::new();
        if reader.read_line(&mut header).is_err() || header.trim().is_empty() {
            break;
        }
        if let Some((name, value)) = header.split_once(':') {
            headers.push((name.trim().to_ascii_lowercase(), value.trim().to_string()));
        }
    }
    let length: usize = headers
        .iter()
        .find(|(n, _)| n == "content-length")
        .and_then(|(_, v)| v.parse().ok())
        .unwrap_or(0);
    let mut body = vec![0; length];
    if reader.read_exact(&mut body).is_err() {
        return;
    }
    recorded.lock().expect("lock").push(Recorded {
        method,
        path,
        headers,
        body: String::from_utf8_lossy(&body).into_owned(),
    });
    std::thread::sleep(canned.delay);
    let mut response = format!(
        "HTTP/1.1 {} Scripted\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\
         Connection: close\r\n",
        canned.status,
        canned.body.len()
    );
    for (name, value) in &canned.headers {
        response.push_str(&format!("{name}: {value}\r\n"));
    }
    response.push_str("\r\n");
    response.push_str(&canned.body);
    let mut stream = reader.into_inner();
    // The client may have given up (a time-out): ignore write errors.
    let _ = stream.write_all(response.as_bytes());
    let _ = stream.flush();
}

/// A round-3 request whose host prompt is `SYSTEM` / `user`.
pub(crate) fn sample_request(user: &str) -> PlanRequest {
    PlanRequest {
        round: 3,
        reask: 0,
        task: "Put the apple in the fridge".into(),
        inventory: vec!["apple".into()],
        history: vec![HistoryEntry {
            round: 1,
            text: "Go to, apple".into(),
            subtask: None,
            success: true,
        }],
        feedback: Some("Unable to pick, the hand is full".into()),
        observation: Observation {
            room: Some("kitchen".into()),
            views: Vec::new(),
            inventory: vec!["apple".into()],
        },
        models: Vec::new(),
        prompt: Prompt {
            system: "SYSTEM".into(),
            user: user.into(),
        },
        images: Vec::new(),
    }
}
