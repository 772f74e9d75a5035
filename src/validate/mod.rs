//! Validation cases with known answers, their report and plot.

pub mod dambreak;
pub mod hydrostatic;
pub mod report;

pub fn run(_cases: &[String], _report: &std::path::Path, _quick: bool) -> anyhow::Result<()> {
    anyhow::bail!("not yet")
}
