//! The plugin side of the process protocol (`docs/plugins.md`) for Rust plugins: any [`Planner`]
//! or [`Skill`] becomes a program with one call.
//!
//! ```text
//! fn main() -> std::io::Result<()> {
//!     homie_plugin_api::serve::serve_skill(homie_skills::Pick::new())
//! }
//! ```
//!
//! is the whole of the `homie-process-pick` example (`skills/process-pick`).

use crate::{Planner, Skill};
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Value, json};
use std::io::{BufRead, Write};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Version of the process protocol spoken here.
pub const PROTOCOL_VERSION: &str = "0.1.0";

/// How messages are delimited: `HOMIE_FRAMING=length` selects length prefixes, anything else
/// one message per line.
fn length_framing() -> bool {
    std::env::var("HOMIE_FRAMING").is_ok_and(|f| f == "length")
}

fn read(reader: &mut impl BufRead, length: bool) -> std::io::Result<Option<Vec<u8>>> {
    if length {
        let mut prefix = [0u8; 4];
        match reader.read_exact(&mut prefix) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Ok(None),
            Err(e) => return Err(e),
        }
        let mut body = vec![0u8; u32::from_le_bytes(prefix) as usize];
        reader.read_exact(&mut body)?;
        Ok(Some(body))
    } else {
        let mut line = Vec::new();
        Ok((reader.read_until(b'\n', &mut line)? > 0).then_some(line))
    }
}

fn write(writer: &mut impl Write, length: bool, message: &Value) -> std::io::Result<()> {
    let bytes = serde_json::to_vec(message).map_err(std::io::Error::other)?;
    if length {
        writer.write_all(&(bytes.len() as u32).to_le_bytes())?;
        writer.write_all(&bytes)?;
    } else {
        writer.write_all(&bytes)?;
        writer.write_all(b"\n")?;
    }
    writer.flush()
}

fn decode<T: DeserializeOwned>(params: Value) -> Result<T, String> {
    serde_json::from_value(params).map_err(|e| format!("malformed params: {e}"))
}

fn encode<T: Serialize>(value: &T) -> Result<Value, String> {
    serde_json::to_value(value).map_err(|e| format!("cannot encode the result: {e}"))
}

/// Serves requests until the input ends; `handle` answers one `(method, params)`.
fn serve(mut handle: impl FnMut(&str, Value) -> Result<Value, String>) -> std::io::Result<()> {
    let length = length_framing();
    let stdin = std::io::stdin();
    let mut input = stdin.lock();
    let stdout = std::io::stdout();
    let mut output = stdout.lock();
    while let Some(message) = read(&mut input, length)? {
        let request: Value = match serde_json::from_slice(&message) {
            Ok(request) => request,
            Err(e) => {
                write(
                    &mut output,
                    length,
                    &json!({"id": null, "error": format!("invalid request: {e}")}),
                )?;
                continue;
            }
        };
        let id = request.get("id").cloned().unwrap_or(Value::Null);
        let method = request
            .get("method")
            .and_then(Value::as_str)
            .unwrap_or_default()
            .to_string();
        let params = request.get("params").cloned().unwrap_or(Value::Null);
        let answer = catch_unwind(AssertUnwindSafe(|| handle(&method, params)))
            .unwrap_or_else(|_| Err(format!("{method}: the plugin panicked")));
        let response = match answer {
            Ok(result) => json!({"id": id, "result": result}),
            Err(error) => json!({"id": id, "error": error}),
        };
        write(&mut output, length, &response)?;
    }
    Ok(())
}

fn hello(kind: &str, info: Value) -> Value {
    json!({"protocol": "homie-plugin", "version": PROTOCOL_VERSION, "features": [], "kind": kind, "info": info})
}

/// Serves a skill over stdin/stdout until the host closes the input.
pub fn serve_skill(mut skill: impl Skill) -> std::io::Result<()> {
    serve(|method, params| match method {
        "hello" => Ok(hello("skill", encode(&skill.info())?)),
        "begin" => {
            skill.begin(&decode(params)?).map_err(|e| e.to_string())?;
            Ok(Value::Null)
        }
        "step" => encode(&skill.step(&decode(params)?).map_err(|e| e.to_string())?),
        "end" => {
            skill.end();
            Ok(Value::Null)
        }
        other => Err(format!("unknown method `{other}`")),
    })
}

/// Serves a planner over stdin/stdout until the host closes the input.
pub fn serve_planner(mut planner: impl Planner) -> std::io::Result<()> {
    serve(|method, params| match method {
        "hello" => Ok(hello("planner", encode(&planner.info())?)),
        "begin_trial" => {
            planner
                .begin_trial(&decode(params)?)
                .map_err(|e| e.to_string())?;
            Ok(Value::Null)
        }
        "plan" => encode(&planner.plan(&decode(params)?).map_err(|e| e.to_string())?),
        other => Err(format!("unknown method `{other}`")),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_framings_round_trip() {
        for length in [false, true] {
            let mut bytes = Vec::new();
            write(&mut bytes, length, &json!({"id": 1, "result": null})).expect("write");
            write(&mut bytes, length, &json!({"id": 2})).expect("write");
            let mut reader = std::io::BufReader::new(&bytes[..]);
            let first: Value =
                serde_json::from_slice(&read(&mut reader, length).expect("read").expect("one"))
                    .expect("json");
            assert_eq!(first["id"], 1);
            let second: Value =
                serde_json::from_slice(&read(&mut reader, length).expect("read").expect("two"))
                    .expect("json");
            assert_eq!(second["id"], 2);
            assert!(read(&mut reader, length).expect("read").is_none());
        }
    }
}
