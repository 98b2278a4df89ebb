//! The paper's findings counted on twins of the seven (user objects with
//! the same boxes under the names `twin-<object>`), beside the seven's own
//! counts (a `findings.json` of `learn --repeat`): writes `findings.json`
//! and `findings.md` into the twins' folder.
//!
//! `cargo run --release -p babbler --example twin_findings -- DIR SEVEN/findings.json`

use std::path::PathBuf;

use anyhow::Context;
use babbler::findings::{Findings, count};
use babbler::results::{TableJson, read_runs};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let dir = PathBuf::from(args.next().context("give the twins' folder")?);
    let seven: Findings = serde_json::from_str(&std::fs::read_to_string(
        args.next().context("give the seven's findings.json")?,
    )?)?;
    let mut runs = Vec::new();
    for f in &seven.findings {
        if runs
            .iter()
            .any(|r: &Vec<TableJson>| r[0].object == f.object)
        {
            continue;
        }
        let twin = format!("twin-{}", f.object);
        let mut tables = read_runs(&dir.join(&twin), &twin).map_err(anyhow::Error::msg)?;
        // Counted by the rules of the object it twins.
        for t in &mut tables {
            t.object.clone_from(&f.object);
        }
        anyhow::ensure!(!tables.is_empty(), "no runs of {twin} in {}", dir.display());
        runs.push(tables);
    }
    let twins = count(&runs);
    std::fs::write(
        dir.join("findings.json"),
        serde_json::to_string_pretty(&twins)?,
    )?;
    let mut md = String::from(
        "| object | finding | the seven: runs holding | twins: runs holding |\n|---|---|---|---|\n",
    );
    for (a, b) in seven.findings.iter().zip(&twins.findings) {
        anyhow::ensure!(
            a.object == b.object && a.finding == b.finding,
            "findings out of step"
        );
        md.push_str(&format!(
            "| {} | {} | {} of {} | {} of {} |\n",
            a.object, a.finding, a.runs_holding, a.runs, b.runs_holding, b.runs
        ));
    }
    std::fs::write(dir.join("findings.md"), &md)?;
    print!("{md}");
    Ok(())
}
