//! The arguments the benchmark examples share: a directory, then `key=value` options.

use std::path::Path;

use anyhow::Context;

/// The command line after the program's name.
pub struct Args(Vec<String>);

impl Args {
    /// This process's arguments.
    pub fn from_env() -> Self {
        Self(std::env::args().skip(1).collect())
    }

    /// The first argument, the directory the example works in.
    pub fn dir(&self, usage: &str) -> anyhow::Result<&Path> {
        Ok(Path::new(
            self.0.first().context(format!("usage: {usage}"))?,
        ))
    }

    /// The value of `key=…`, or `default`.
    pub fn get(&self, key: &str, default: &str) -> String {
        self.0
            .iter()
            .find_map(|a| a.strip_prefix(&format!("{key}=")).map(str::to_owned))
            .unwrap_or_else(|| default.to_owned())
    }

    /// The demo seeds of `seeds=…` (comma-separated), or of `default`.
    pub fn seeds(&self, default: &str) -> anyhow::Result<Vec<u64>> {
        Ok(self
            .get("seeds", default)
            .split(',')
            .map(str::parse)
            .collect::<Result<_, _>>()?)
    }
}
