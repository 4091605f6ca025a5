//! The summary table of the thesis experiments: printed, and written as JSON.

use std::io;
use std::path::Path;

use serde::Serialize;

/// One line of the summary: an experiment's metric, its value, and the claim it is checked
/// against (if any).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SummaryRow {
    /// Experiment (scenario) name, e.g. `circle_yaw0_low_pass`.
    pub experiment: String,
    /// Mode, `perfect` or `realistic` (or `monte_carlo`).
    pub mode: String,
    /// Metric name, e.g. `rms_radial_error`.
    pub metric: String,
    /// Value (NaN when it could not be computed; written as `null` in JSON).
    pub value: Option<f64>,
    /// Unit of the value, e.g. `%`, `s`, `m`, `deg`.
    pub unit: String,
    /// The thesis' (or the issue's) claim, e.g. `<= 2`, with its bound.
    pub claim: Option<Claim>,
}

/// A numerical claim: the value must be at most (or at least) `bound`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Claim {
    /// The bound.
    pub bound: f64,
    /// True: `value <= bound`; false: `value >= bound`.
    pub at_most: bool,
}

impl Claim {
    /// `value <= bound`.
    pub const fn at_most(bound: f64) -> Self {
        Self {
            bound,
            at_most: true,
        }
    }

    /// `value >= bound`.
    pub const fn at_least(bound: f64) -> Self {
        Self {
            bound,
            at_most: false,
        }
    }

    /// Whether `value` satisfies the claim (a missing value never does).
    pub fn holds(&self, value: Option<f64>) -> bool {
        match value {
            Some(v) if v.is_finite() => {
                if self.at_most {
                    v <= self.bound
                } else {
                    v >= self.bound
                }
            }
            _ => false,
        }
    }
}

impl SummaryRow {
    /// A row; a non-finite `value` is stored as `None`.
    pub fn new(experiment: &str, mode: &str, metric: &str, value: f64, unit: &str) -> Self {
        Self {
            experiment: experiment.to_owned(),
            mode: mode.to_owned(),
            metric: metric.to_owned(),
            value: value.is_finite().then_some(value),
            unit: unit.to_owned(),
            claim: None,
        }
    }

    /// The same row checked against `claim`.
    pub fn with_claim(mut self, claim: Claim) -> Self {
        self.claim = Some(claim);
        self
    }

    /// `Some(true/false)` when the row carries a claim.
    pub fn passes(&self) -> Option<bool> {
        self.claim.map(|c| c.holds(self.value))
    }

    /// Whether the row's claim passed or failed, or the row is an observation without a claim.
    pub fn status(&self) -> Status {
        match self.passes() {
            Some(true) => Status::Passed,
            Some(false) => Status::Failed,
            None => Status::Observation,
        }
    }
}

/// What a [`SummaryRow`] says: its claim passed, its claim failed, or it has no claim and
/// records an observation (a figure the thesis does not bound, such as the realistic roll
/// step's overshoot), which can neither pass nor fail.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The value satisfies the row's claim.
    Passed,
    /// The value breaks the row's claim (or could not be computed).
    Failed,
    /// No claim: the value is recorded, not checked.
    Observation,
}

impl Status {
    /// The word of the printed table and of `summary.json`: `passed`, `failed`,
    /// `observation`.
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Passed => "passed",
            Self::Failed => "failed",
            Self::Observation => "observation",
        }
    }
}

/// The whole table.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Summary {
    /// The rows, in the order they were added.
    pub rows: Vec<SummaryRow>,
}

#[derive(Serialize)]
struct JsonRow<'a> {
    #[serde(flatten)]
    row: &'a SummaryRow,
    status: Status,
}

impl Summary {
    /// Append a row.
    pub fn push(&mut self, row: SummaryRow) {
        self.rows.push(row);
    }

    /// Number of rows whose claim fails.
    pub fn failures(&self) -> usize {
        self.rows
            .iter()
            .filter(|r| r.passes() == Some(false))
            .count()
    }

    /// The table as aligned text: one row per line under a header, each with its claim and its
    /// [`Status`] (`passed`, `FAILED` in capitals to stand out, or `observation` for a row
    /// without a claim).
    pub fn to_table(&self) -> String {
        let head = [
            "experiment",
            "mode",
            "metric",
            "value",
            "unit",
            "claim",
            "status",
        ];
        let cells: Vec<[String; 7]> = self
            .rows
            .iter()
            .map(|r| {
                [
                    r.experiment.clone(),
                    r.mode.clone(),
                    r.metric.clone(),
                    r.value.map_or("n/a".to_owned(), |v| format!("{v:.4}")),
                    r.unit.clone(),
                    r.claim.map_or(String::new(), |c| {
                        format!("{} {}", if c.at_most { "<=" } else { ">=" }, c.bound)
                    }),
                    match r.status() {
                        Status::Failed => "FAILED".to_owned(),
                        status => status.as_str().to_owned(),
                    },
                ]
            })
            .collect();
        let mut width = head.map(str::len);
        for c in &cells {
            for (w, s) in width.iter_mut().zip(c) {
                *w = (*w).max(s.len());
            }
        }
        let line = |c: &[String]| {
            let mut s = String::new();
            for (i, (cell, w)) in c.iter().zip(width).enumerate() {
                if i == 3 {
                    s.push_str(&format!("{cell:>w$}  "));
                } else {
                    s.push_str(&format!("{cell:<w$}  "));
                }
            }
            s.trim_end().to_owned()
        };
        let mut out = line(&head.map(String::from));
        out.push('\n');
        out.push_str(&"-".repeat(width.iter().sum::<usize>() + 12));
        out.push('\n');
        for c in &cells {
            out.push_str(&line(c));
            out.push('\n');
        }
        out
    }

    /// The table as pretty JSON: `{"rows": [{experiment, mode, metric, value, unit, claim,
    /// status}, ...], "failures": n}`, `status` one of `"passed"`, `"failed"` and
    /// `"observation"` (no claim).
    pub fn to_json(&self) -> String {
        let rows: Vec<JsonRow<'_>> = self
            .rows
            .iter()
            .map(|row| JsonRow {
                row,
                status: row.status(),
            })
            .collect();
        serde_json::to_string_pretty(&serde_json::json!({
            "rows": rows,
            "failures": self.failures(),
        }))
        .unwrap_or_default()
    }

    /// Write [`Summary::to_json`] to `path` (parent directories are created).
    pub fn write_json(&self, path: &Path) -> io::Result<()> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)?;
        }
        std::fs::write(path, self.to_json())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn claims_pass_and_fail_and_serialise() {
        let mut s = Summary::default();
        s.push(
            SummaryRow::new("circle", "perfect", "rms_radial_error", 1.5, "%")
                .with_claim(Claim::at_most(2.0)),
        );
        s.push(
            SummaryRow::new("circle", "realistic", "rms_radial_error", 12.0, "%")
                .with_claim(Claim::at_most(10.0)),
        );
        s.push(
            SummaryRow::new("x", "perfect", "nan", f64::NAN, "s").with_claim(Claim::at_least(0.0)),
        );
        s.push(SummaryRow::new(
            "roll_step",
            "realistic",
            "overshoot",
            60.0,
            "%",
        ));
        assert_eq!(s.failures(), 2);
        let table = s.to_table();
        let lines: Vec<&str> = table.lines().collect();
        assert!(lines[0].ends_with("status"), "{table}");
        assert!(lines[2].ends_with("passed"), "{table}");
        assert!(lines[3].ends_with("FAILED"), "{table}");
        assert!(
            lines[4].contains("n/a") && lines[4].ends_with("FAILED"),
            "{table}"
        );
        assert!(lines[5].ends_with("observation"), "{table}");
        let v: serde_json::Value = serde_json::from_str(&s.to_json()).unwrap();
        assert_eq!(v["failures"], 2);
        assert_eq!(v["rows"][0]["value"], 1.5);
        assert_eq!(v["rows"][0]["status"], "passed");
        assert_eq!(v["rows"][1]["status"], "failed");
        assert_eq!(v["rows"][3]["status"], "observation");
        assert!(v["rows"][3]["claim"].is_null());
        assert!(v["rows"][2]["value"].is_null());
    }
}
