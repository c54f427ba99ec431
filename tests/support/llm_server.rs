//! A real OpenAI-compatible model server for the `llm` planner's end-to-end tests: llama.cpp
//! (xllamacpp) serving SmolLM2-135M, started by `planners/llm/server/serve.py` from the virtual
//! environment `.ci/run` installs (`target/llm-venv`, or the Python named by `HOMIE_LLM_PYTHON`).

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

/// A running model server; stopped (its standard input closed, then killed) when dropped.
pub struct LlmServer {
    child: Child,
    stdin: Option<ChildStdin>,
    /// The `[llm] base_url` to use (`http://127.0.0.1:PORT/v1`).
    pub base_url: String,
}

/// The Python interpreter of the server's virtual environment, when one is installed.
fn python() -> Option<PathBuf> {
    if let Some(path) = std::env::var_os("HOMIE_LLM_PYTHON") {
        return Some(PathBuf::from(path));
    }
    let venv = crate::root().join("target/llm-venv/bin/python");
    venv.exists().then_some(venv)
}

impl LlmServer {
    /// Starts the server on a free port and waits until it is healthy. Returns `None` (after
    /// saying so on stderr) when no server environment is installed, unless
    /// `HOMIE_REQUIRE_LLM_SERVER` is set (as in CI), where that is a failure.
    pub fn start() -> Option<LlmServer> {
        let Some(python) = python() else {
            assert!(
                std::env::var_os("HOMIE_REQUIRE_LLM_SERVER").is_none(),
                "HOMIE_REQUIRE_LLM_SERVER is set but no server environment is installed \
                 (set HOMIE_LLM_PYTHON or create target/llm-venv as .ci/run does)"
            );
            eprintln!(
                "skipped: no llm server environment (python3 -m venv target/llm-venv && \
                 target/llm-venv/bin/pip install --no-deps --require-hashes -r \
                 planners/llm/server/requirements.txt)"
            );
            return None;
        };
        let script = crate::root().join("planners/llm/server/serve.py");
        let mut child = Command::new(&python)
            .arg(&script)
            .args(["--port", "0", "--threads", "1", "--ctx", "4096"])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {}: {e}", python.display()));
        let stdin = child.stdin.take();
        let stdout = child.stdout.take().expect("piped stdout");
        let (sender, receiver) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                if let Some(url) = line.strip_prefix("ready ") {
                    let _ = sender.send(url.trim().to_string());
                    return;
                }
            }
        });
        let base_url = match receiver.recv_timeout(Duration::from_secs(180)) {
            Ok(url) => url,
            Err(_) => {
                let _ = child.kill();
                panic!("the llm server did not become ready within 180 s");
            }
        };
        Some(LlmServer {
            child,
            stdin,
            base_url,
        })
    }

    /// Stops the server and waits for it to exit.
    pub fn stop(mut self) {
        self.shut_down();
    }

    fn shut_down(&mut self) {
        drop(self.stdin.take());
        for _ in 0..50 {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for LlmServer {
    fn drop(&mut self) {
        self.shut_down();
    }
}
