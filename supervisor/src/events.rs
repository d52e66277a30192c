//! The supervisor's event log: one JSON object per line in `RUN_DIR/events.jsonl`.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::time::Instant;

use serde_json::{Value, json};

pub struct EventLog {
    out: BufWriter<File>,
    started: Instant,
}

impl EventLog {
    pub fn create(path: &Path) -> std::io::Result<Self> {
        Ok(Self {
            out: BufWriter::new(File::create(path)?),
            started: Instant::now(),
        })
    }

    /// Appends `{"t_wall_s": .., "event": .., "process": .., ...fields}` and flushes, so
    /// the log is complete whatever happens to the supervisor next.
    pub fn record(&mut self, event: &str, process: &str, fields: Value) {
        let mut line = json!({
            "t_wall_s": self.started.elapsed().as_secs_f64(),
            "event": event,
            "process": process,
        });
        if let (Some(line), Value::Object(fields)) = (line.as_object_mut(), fields) {
            line.extend(fields);
        }
        let written = writeln!(self.out, "{line}").and_then(|()| self.out.flush());
        if let Err(e) = written {
            tracing::error!(error = %e, "cannot write the event log");
        }
    }
}
