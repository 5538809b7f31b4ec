//! `cropdust batch`: many designs in, one result row per design out, evaluated in parallel.
//!
//! Rows are read completely and checked before anything runs; results are collected in input
//! order, and each evaluation depends only on its own design, so the output is bit-identical for
//! any thread count.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use cropdust_core::{Design, NVARS, Outcome, Real, VAR_NAMES};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use crate::cli_error::CliError;
use crate::evaluation::{OUTCOME_FIELDS, evaluate, evaluator, outcome_json, outcome_values};
use crate::io::{self, DesignArgs, HostScenario, ScenarioArgs};

/// Arguments of `cropdust batch`.
#[derive(clap::Args, Debug)]
pub struct BatchArgs {
    /// Designs: CSV with a header of variable names (`.csv`), or JSON lines, one object per line
    /// (`.jsonl`, `.ndjson`, `.json`). Missing variables come from the base design
    /// (--design/--set, default the centre of the seed bounds); an optional `id` column is copied.
    #[arg(value_name = "DESIGNS")]
    input: PathBuf,
    #[command(flatten)]
    scenario: ScenarioArgs,
    #[command(flatten)]
    base: DesignArgs,
    /// Output file (default: standard output).
    #[arg(long, short, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Write JSON lines instead of CSV.
    #[arg(long)]
    json: bool,
    /// Evaluate in f64 instead of the production f32.
    #[arg(long)]
    f64: bool,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
}

/// One input row: its id and its design.
#[derive(Clone, Debug)]
pub struct Row {
    /// The `id` column, or the row number (1-based) when there is none.
    pub id: String,
    /// The design.
    pub design: Design<f64>,
}

fn rows_from_values(base: &Design<f64>, values: Vec<(String, [Option<f64>; NVARS])>) -> Vec<Row> {
    let b = base.to_array();
    values
        .into_iter()
        .map(|(id, v)| Row {
            id,
            design: Design::from_array(std::array::from_fn(|i| v[i].unwrap_or(b[i]))),
        })
        .collect()
}

/// Reads the designs of a batch file (CSV or JSON lines), over a base design.
pub fn read_rows(p: &Path, base: &Design<f64>) -> Result<Vec<Row>, CliError> {
    let text = io::read_text(p, "batch file")?;
    let src = p.display().to_string();
    let ext = p
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default();
    let mut values = Vec::new();
    match ext.as_str() {
        "csv" => {
            let mut rd = csv::ReaderBuilder::new()
                .trim(csv::Trim::All)
                .from_reader(text.as_bytes());
            let headers = rd
                .headers()
                .map_err(|e| CliError::input(format!("batch file {src}: {e}")))?
                .clone();
            let mut cols = Vec::new();
            let mut id_col = None;
            for (c, h) in headers.iter().enumerate() {
                if h == "id" {
                    id_col = Some(c);
                } else {
                    cols.push((c, io::var_index(h, &format!("batch file {src}: header"))?));
                }
            }
            for (r, rec) in rd.records().enumerate() {
                let line = r + 2;
                let rec = rec.map_err(|e| CliError::input(format!("batch file {src}: {e}")))?;
                let mut v = [None; NVARS];
                for &(c, i) in &cols {
                    let cell = rec.get(c).unwrap_or("");
                    let x = io::parse_finite(cell).map_err(|m| {
                        CliError::input(format!(
                            "batch file {src}: line {line}: {} = {cell:?}: {m}",
                            VAR_NAMES[i]
                        ))
                    })?;
                    v[i] = Some(x);
                }
                let id = match id_col {
                    Some(c) => rec.get(c).unwrap_or("").to_string(),
                    None => (r + 1).to_string(),
                };
                values.push((id, v));
            }
        }
        "jsonl" | "ndjson" | "json" => {
            for (r, line) in text.lines().enumerate() {
                if line.trim().is_empty() {
                    continue;
                }
                let ctx = format!("batch file {src}: line {}", r + 1);
                let mut m: BTreeMap<String, serde_json::Value> = serde_json::from_str(line)
                    .map_err(|e| CliError::input(format!("{ctx}: {e}")))?;
                let id = match m.remove("id") {
                    Some(serde_json::Value::String(s)) => s,
                    Some(v) => v.to_string(),
                    None => (values.len() + 1).to_string(),
                };
                values.push((id, io::parse_design_map(&m, &ctx)?));
            }
        }
        _ => {
            return Err(CliError::input(format!(
                "batch file {src}: expected a .csv or .jsonl (JSON lines) file"
            )));
        }
    }
    if values.is_empty() {
        return Err(CliError::input(format!("batch file {src}: no designs")));
    }
    let rows = rows_from_values(base, values);
    for (r, row) in rows.iter().enumerate() {
        io::check_design(
            &row.design,
            &format!("batch file {src}: design {} (id {})", r + 1, row.id),
        )?;
    }
    Ok(rows)
}

/// A thread pool of `threads` workers (default: rayon's choice).
pub fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool, CliError> {
    // 16 MiB stacks (virtual memory, touched only as used): the evaluators live on the workers'
    // stacks, and the fixed-point one's inlined kernels keep frames beyond rayon's 2 MiB default.
    let mut b = rayon::ThreadPoolBuilder::new().stack_size(16 << 20);
    if let Some(n) = threads {
        if n == 0 {
            return Err(CliError::input("--threads must be at least 1"));
        }
        b = b.num_threads(n);
    }
    b.build()
        .map_err(|e| CliError::input(format!("cannot start worker threads: {e}")))
}

/// A progress bar on standard error (hidden when it is not a terminal).
pub fn progress(n: u64, what: &str) -> ProgressBar {
    let pb = ProgressBar::new(n);
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({eta} left)") {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_message(what.to_string());
    pb
}

/// Evaluates designs in parallel, results in input order, with a progress bar named `what`.
pub fn evaluate_all<R: Real>(
    h: &HostScenario,
    designs: &[Design<f64>],
    threads: Option<usize>,
    what: &str,
) -> Result<Vec<Outcome<R>>, CliError> {
    let pb = progress(designs.len() as u64, what);
    let res = evaluate_all_with(h, designs, threads, &pb);
    pb.finish_and_clear();
    res
}

/// [`evaluate_all`] advancing the progress bar `pb` (the Python bindings pass a hidden one).
pub fn evaluate_all_with<R: Real>(
    h: &HostScenario,
    designs: &[Design<f64>],
    threads: Option<usize>,
    pb: &ProgressBar,
) -> Result<Vec<Outcome<R>>, CliError> {
    let ev = evaluator::<R>(h)?;
    pool(threads)?.install(|| {
        designs
            .par_iter()
            .map_init(
                || ev.clone(),
                |ev, d| {
                    let o = evaluate(ev, d);
                    pb.inc(1);
                    o
                },
            )
            .collect()
    })
}

fn write_out(out: Option<&Path>, text: &str) -> Result<(), CliError> {
    match out {
        Some(p) => io::write_text(p, text),
        None => {
            print!("{text}");
            Ok(())
        }
    }
}

/// CSV text of designs and outcomes, with leading key columns.
pub fn results_csv<R: Real>(
    keys: &[&str],
    key_values: &[Vec<String>],
    designs: &[Design<f64>],
    outs: &[Outcome<R>],
) -> Result<String, CliError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let header: Vec<&str> = keys
        .iter()
        .copied()
        .chain(VAR_NAMES)
        .chain(OUTCOME_FIELDS)
        .collect();
    let fail = |e: csv::Error| CliError::input(format!("cannot write CSV: {e}"));
    w.write_record(&header).map_err(fail)?;
    for ((k, d), o) in key_values.iter().zip(designs).zip(outs) {
        let row: Vec<String> = k
            .iter()
            .cloned()
            .chain(d.to_array().iter().map(|x| format!("{x:?}")))
            .chain(outcome_values(o))
            .collect();
        w.write_record(&row).map_err(fail)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| CliError::input(format!("cannot write CSV: {e}")))?;
    String::from_utf8(bytes).map_err(|e| CliError::input(format!("cannot write CSV: {e}")))
}

fn run_typed<R: Real>(a: &BatchArgs, h: &HostScenario, rows: &[Row]) -> Result<(), CliError> {
    let designs: Vec<Design<f64>> = rows.iter().map(|r| r.design).collect();
    let outs = evaluate_all::<R>(h, &designs, a.threads, "batch")?;
    let text = if a.json {
        let mut s = String::new();
        for ((r, d), o) in rows.iter().zip(&designs).zip(&outs) {
            let j = serde_json::json!({
                "id": r.id,
                "precision": R::NAME,
                "design": io::design_json(d),
                "outcome": outcome_json(o),
            });
            s.push_str(&j.to_string());
            s.push('\n');
        }
        s
    } else {
        let keys: Vec<Vec<String>> = rows.iter().map(|r| vec![r.id.clone()]).collect();
        results_csv(&["id"], &keys, &designs, &outs)?
    };
    write_out(a.out.as_deref(), &text)
}

/// Runs `cropdust batch`.
pub fn run(a: BatchArgs) -> Result<(), CliError> {
    let h = a.scenario.load()?;
    let (base, _) = a.base.load_host(&h)?;
    let rows = read_rows(&a.input, &base)?;
    if a.f64 {
        run_typed::<f64>(&a, &h, &rows)
    } else {
        run_typed::<f32>(&a, &h, &rows)
    }
}
