//! The format of `trials.csv`: one [`TrialRow`] a line, through the `csv` crate and serde,
//! so the row struct alone says the columns, their order and the header. The text is what
//! it has always been (the same header, sigma as Rust prints it, torques and times with
//! three decimals), so a file written before reads back the same.
//!
//! Reading is strict but forgiving of one thing: a last line without its newline is a trial
//! the run was writing when it was killed, and is dropped with a warning.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use csv::StringRecord;

use crate::experiments::trial_row::TrialRow;

/// The header of `trials.csv`: [`TrialRow`]'s field names, in order.
pub fn header() -> Result<StringRecord> {
    // csv writes a struct's header only before its first row, and a journal may have none
    // yet: the header is the first line of a placeholder row written with its header.
    let mut w = csv::WriterBuilder::new()
        .has_headers(true)
        .from_writer(Vec::new());
    w.serialize(TrialRow::default())
        .context("writing the header of trials.csv")?;
    let text = w
        .into_inner()
        .map_err(|e| anyhow!("writing the header of trials.csv: {}", e.error()))?;
    let mut r = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(text.as_slice());
    Ok(r.headers()
        .context("reading back the header of trials.csv")?
        .clone())
}

/// A writer of `trials.csv` rows into `out`; the header is the caller's (see [`write()`]).
pub fn row_writer<W: Write>(out: W) -> csv::Writer<W> {
    csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(out)
}

/// Writes the header and `rows` to `out`.
pub fn write<W: Write>(out: W, rows: &[TrialRow]) -> Result<()> {
    let mut w = row_writer(out);
    w.write_record(&header()?)?;
    for r in rows {
        w.serialize(r)?;
    }
    w.flush()?;
    Ok(())
}

/// The rows of a `trials.csv` (`path` names it in errors). A last line cut short (the run
/// was killed while writing it) is dropped with a warning; any other bad line is an error
/// naming its line and column.
pub fn parse(path: &Path, text: &str) -> Result<Vec<TrialRow>> {
    let whole = match text.rfind('\n') {
        // Something after the last newline: a line cut short (the header alone, without a
        // newline, is whole).
        Some(end) if end + 1 < text.len() => {
            eprintln!(
                "{}:{}: the last line is cut short (the run was killed while writing it); that trial runs again",
                path.display(),
                text[..end].matches('\n').count() + 2
            );
            &text[..=end]
        }
        _ => text,
    };
    if whole.is_empty() {
        return Ok(Vec::new());
    }
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(whole.as_bytes());
    let expected = header()?;
    let found = reader
        .headers()
        .map_err(|e| anyhow!("{}:1: {e}", path.display()))?
        .clone();
    if found != expected {
        bail!(
            "{}:1: not a trials file: the header is '{}', expected '{}'",
            path.display(),
            found.iter().collect::<Vec<_>>().join(","),
            expected.iter().collect::<Vec<_>>().join(",")
        );
    }
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| located(path, &expected, &e))?;
        let row = record
            .deserialize(Some(&expected))
            .map_err(|e| match e.kind() {
                csv::ErrorKind::Deserialize { err, .. } => {
                    let line = record.position().map_or(0, csv::Position::line);
                    match err.field().and_then(|i| usize::try_from(i).ok()) {
                        Some(i) => anyhow!(
                            "{}:{line}: {}: '{}': {}",
                            path.display(),
                            expected.get(i).unwrap_or("?"),
                            record.get(i).unwrap_or(""),
                            err.kind()
                        ),
                        // The row's own checks name their column themselves.
                        None => anyhow!("{}:{line}: {}", path.display(), err.kind()),
                    }
                }
                _ => located(path, &expected, &e),
            })?;
        rows.push(row);
    }
    Ok(rows)
}

/// A reading error with its file and line.
fn located(path: &Path, header: &StringRecord, e: &csv::Error) -> anyhow::Error {
    let line = e.position().map_or(0, csv::Position::line);
    match e.kind() {
        csv::ErrorKind::UnequalLengths { len, .. } => anyhow!(
            "{}:{line}: {len} fields, expected {} ({})",
            path.display(),
            header.len(),
            header.iter().collect::<Vec<_>>().join(",")
        ),
        _ => anyhow!("{}:{line}: {e}", path.display()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::trial_row::FailureReason;

    /// A run of the classic method at sigma 0, 0.5 and 5 mm, written by the journal as it
    /// was before it used the csv crate (its own writer and parser).
    const BEFORE: &str = include_str!("../../tests/fixtures/trials-classic/trials.csv");
    /// The same with obstacles and the neurosymbolic method.
    const BEFORE_OBSTACLES: &str = include_str!("../../tests/fixtures/trials-obstacles/trials.csv");

    fn row(sigma_mm: f64, seed: u64, reason: Option<FailureReason>) -> TrialRow {
        TrialRow {
            method: "classic".into(),
            sigma_mm,
            obstacles: true,
            seed,
            success: reason.is_none(),
            steps: 4,
            failure_reason: reason,
            max_insert_torque_nm: 4.8,
            sim_s: 17.25,
            wall_s: 3.5,
        }
    }

    fn text(rows: &[TrialRow]) -> String {
        let mut out = Vec::new();
        write(&mut out, rows).unwrap();
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn the_header_is_the_one_trials_csv_has_always_had() {
        let h = header().unwrap();
        assert_eq!(
            h.iter().collect::<Vec<_>>().join(","),
            "method,sigma_mm,obstacles,seed,success,steps,failure_reason,max_insert_torque_nm,sim_s,wall_s"
        );
        assert_eq!(text(&[]), format!("{}\n", BEFORE.lines().next().unwrap()));
    }

    #[test]
    fn a_file_written_before_reads_back_and_is_written_again_byte_for_byte() {
        for before in [BEFORE, BEFORE_OBSTACLES] {
            let rows = parse(Path::new("trials.csv"), before).unwrap();
            assert_eq!(rows.len(), before.lines().count() - 1);
            assert_eq!(text(&rows), before);
        }
        let rows = parse(Path::new("trials.csv"), BEFORE).unwrap();
        assert_eq!(
            rows[4],
            TrialRow {
                method: "classic".into(),
                sigma_mm: 5.0,
                obstacles: false,
                seed: 10,
                success: false,
                steps: 6,
                failure_reason: Some(FailureReason::NoEngagement),
                max_insert_torque_nm: 0.065,
                sim_s: 22.33,
                wall_s: 7.785,
            }
        );
        assert_eq!(rows[2].sigma_mm.to_bits(), 0.5_f64.to_bits());
    }

    #[test]
    fn rows_read_back_as_written_and_a_cut_last_line_is_dropped() {
        let rows = [
            row(0.5, 3, None),
            row(2.0, 4, Some(FailureReason::NoEngagement)),
        ];
        let text = text(&rows);
        assert!(
            text.ends_with("\nclassic,2,true,4,false,4,no_engagement,4.800,17.250,3.500\n"),
            "{text}"
        );
        let path = Path::new("trials.csv");
        let back = parse(path, &text).unwrap();
        assert_eq!(back, rows);
        // Killed mid-line: the line is not a trial.
        let cut = format!("{text}classic,1,true,9,fal");
        assert_eq!(parse(path, &cut).unwrap(), rows);
        // The header alone, with or without its newline, is a file without trials.
        let head = text.lines().next().unwrap();
        assert!(parse(path, head).unwrap().is_empty());
        assert!(parse(path, &format!("{head}\n")).unwrap().is_empty());
        assert!(parse(path, "").unwrap().is_empty());
    }

    #[test]
    fn a_bad_line_is_an_error_naming_its_line_and_column() {
        let path = Path::new("trials.csv");
        let text = text(&[row(0.5, 3, None), row(2.0, 4, None)]);
        let bad = text.replacen("true,3,true", "true,3,maybe", 1);
        let err = parse(path, &bad).unwrap_err().to_string();
        assert!(err.starts_with("trials.csv:2: success: 'maybe'"), "{err}");
        let bad = text.replacen(",3,", ",x,", 1);
        let err = parse(path, &bad).unwrap_err().to_string();
        assert!(err.starts_with("trials.csv:2: seed: 'x'"), "{err}");
        let bad = text.replacen(",4,,", ",4,molten,", 1);
        let err = parse(path, &bad).unwrap_err().to_string();
        assert!(
            err.starts_with("trials.csv:2: failure_reason: 'molten'"),
            "{err}"
        );
        let bad = text.replacen(",17.250,", ",", 1);
        let err = parse(path, &bad).unwrap_err().to_string();
        assert!(
            err.starts_with("trials.csv:2: 9 fields, expected 10"),
            "{err}"
        );
        let err = parse(path, "a,b\n").unwrap_err().to_string();
        assert!(err.contains("trials.csv:1: not a trials file"), "{err}");
    }
}
