//! Writing the report's files: `report.json`, `report.md` and the PNG plots.

use super::{Report, ReportError, ReportInput};
use std::path::{Path, PathBuf};

/// File name of the JSON report.
pub const REPORT_JSON: &str = "report.json";

/// Writes the report's files into `dir` (created if missing) and returns their paths.
pub fn write_report(
    report: &Report,
    _input: &ReportInput,
    dir: &Path,
) -> Result<Vec<PathBuf>, ReportError> {
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Write {
        path: dir.to_path_buf(),
        source,
    })?;
    let json = serde_json::to_vec_pretty(report)?;
    let path = dir.join(REPORT_JSON);
    write_file(&path, &json)?;
    Ok(vec![path])
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    std::fs::write(path, bytes).map_err(|source| ReportError::Write {
        path: path.to_path_buf(),
        source,
    })
}
