//! Interoperability: MSC/NX Nastran bulk data decks and ROSS rotor files, in and out.
//!
//! Importers produce a `whirl/1` [`Document`] (so the result can be saved, edited and built
//! like any model) together with a [`Report`] listing everything the source holds that Whirl
//! could not carry over exactly. Nothing is dropped silently: an unsupported card, field or
//! element kind is a report line naming file and line; a malformed one is an
//! [`ImportError`] naming file, line and field. Exporters take a document and also return a
//! report of what the target format cannot hold.

pub mod bulk;
pub mod nastran;
mod nastran_out;
pub mod ross;

use std::fmt;
use std::path::Path;

use crate::model::{Document, FeModel, load_str, parse_document};

pub use nastran_out::{NastranExportOptions, export_nastran};
pub use ross::export_ross;

/// How much a report line matters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    /// Something in the source that Whirl left out.
    Unsupported,
    /// Carried over, but not exactly (the line says how).
    Approximated,
    /// Carried over exactly, or of no consequence to Whirl's analyses; said for the record.
    Note,
}

impl Severity {
    /// A short label.
    pub fn as_str(self) -> &'static str {
        match self {
            Severity::Unsupported => "unsupported",
            Severity::Approximated => "approximated",
            Severity::Note => "note",
        }
    }
}

/// One line of an import or export report.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportLine {
    /// How much it matters.
    pub severity: Severity,
    /// File it concerns (empty for the model as a whole).
    pub file: String,
    /// 1-based line, when there is one.
    pub line: Option<usize>,
    /// Card or element kind, e.g. `CBUSH 12` or `ShaftElement_3`.
    pub item: String,
    /// What happened, in a sentence.
    pub message: String,
}

impl fmt::Display for ReportLine {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.file.is_empty(), self.line) {
            (false, Some(l)) => write!(f, "{}:{l}: ", self.file)?,
            (false, None) => write!(f, "{}: ", self.file)?,
            _ => {}
        }
        if !self.item.is_empty() {
            write!(f, "{}: ", self.item)?;
        }
        write!(f, "{}: {}", self.severity.as_str(), self.message)
    }
}

/// Everything an import or export could not carry over exactly.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Report {
    /// In the order found.
    pub lines: Vec<ReportLine>,
}

impl Report {
    /// Adds a line.
    pub fn push(
        &mut self,
        severity: Severity,
        file: &str,
        line: Option<usize>,
        item: impl Into<String>,
        message: impl Into<String>,
    ) {
        self.lines.push(ReportLine {
            severity,
            file: file.to_owned(),
            line,
            item: item.into(),
            message: message.into(),
        });
    }

    /// Lines of one severity.
    pub fn count(&self, s: Severity) -> usize {
        self.lines.iter().filter(|l| l.severity == s).count()
    }

    /// Whether any line is unsupported or approximated.
    pub fn is_lossy(&self) -> bool {
        self.lines.iter().any(|l| l.severity != Severity::Note)
    }
}

/// Reports the `[analysis]` settings of `doc` that the `target` file does not keep (a Nastran
/// deck keeps the speed range, as its CAMPBLL speeds: `keeps_speeds`). They shape what is
/// computed, not the model, so they are notes.
pub(crate) fn report_analysis(
    doc: &Document,
    target: &str,
    keeps_speeds: bool,
    report: &mut Report,
) {
    let a = &doc.analysis;
    let mut left: Vec<&str> = Vec::new();
    if !keeps_speeds && (a.speed_range.is_some() || a.speed_count.is_some()) {
        left.push("speed range");
    }
    for (set, name) in [
        (a.modes.is_some(), "tracked modes"),
        (a.orders.is_some(), "orders"),
        (a.operating.is_some(), "operating range"),
    ] {
        if set {
            left.push(name);
        }
    }
    if !left.is_empty() {
        report.push(
            Severity::Note,
            "",
            None,
            "analysis".to_owned(),
            format!(
                "the {} of the [analysis] section are not written to the {target} file",
                left.join(", ")
            ),
        );
    }
}

/// Reports the nonlinear elements of `doc`, which neither export format carries (cubic and
/// tabulated bearing springs, rubs, squeeze-film dampers, cracks): each one is left out of the
/// written file, and its linear part, where it has one, is written.
pub(crate) fn report_nonlinear(doc: &Document, target: &str, report: &mut Report) {
    let mut left_out = |item: String, what: &str| {
        report.push(
            Severity::Unsupported,
            "",
            None,
            item,
            format!("{what} is not written to the {target} file (Whirl's nonlinear analyses only)"),
        );
    };
    for b in &doc.bearings {
        if b.cubic.is_some() {
            left_out(format!("bearing {}", b.name), "the cubic spring");
        }
        if b.force_table.is_some() {
            left_out(format!("bearing {}", b.name), "the tabulated spring force");
        }
    }
    for (i, r) in doc.rubs.iter().enumerate() {
        left_out(format!("rubs[{i}] {}", r.name), "the rub contact");
    }
    for (i, f) in doc.squeeze_films.iter().enumerate() {
        left_out(
            format!("squeeze_films[{i}] {}", f.name),
            "the squeeze-film damper",
        );
    }
    for (i, c) in doc.cracks.iter().enumerate() {
        left_out(format!("cracks[{i}] {}", c.name), "the breathing crack");
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for l in &self.lines {
            writeln!(f, "{l}")?;
        }
        Ok(())
    }
}

/// A source that could not be read or is malformed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct ImportError {
    /// File, as named.
    pub file: String,
    /// 1-based line, when the problem has one.
    pub line: Option<usize>,
    /// What is wrong (naming the card and field where there is one).
    pub message: String,
}

impl ImportError {
    /// An error about a whole file.
    pub fn whole(file: &str, message: impl Into<String>) -> Self {
        Self {
            file: file.to_owned(),
            line: None,
            message: message.into(),
        }
    }
}

impl fmt::Display for ImportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{l}: {}", self.file, self.message),
            None => write!(f, "{}: {}", self.file, self.message),
        }
    }
}

/// A model that cannot be written in the target format.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ExportError(pub String);

/// Model file formats Whirl reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Whirl's own `whirl/1` TOML.
    Whirl,
    /// A Nastran bulk data deck.
    Nastran,
    /// A ROSS rotor file (TOML as `Rotor.save` writes it).
    Ross,
}

impl Format {
    /// A short name for messages.
    pub fn as_str(self) -> &'static str {
        match self {
            Format::Whirl => "whirl/1",
            Format::Nastran => "Nastran",
            Format::Ross => "ROSS",
        }
    }
}

/// Which format a file is in: `.bdf`, `.dat`, `.nas` (and `.blk`, `.bulk`) are Nastran decks;
/// a TOML file is ROSS's when its content says so (element tables such as
/// `["ShaftElement_0"]`, or `ross_version`), otherwise `whirl/1`.
pub fn detect(path: &Path, text: &str) -> Format {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if matches!(ext.as_str(), "bdf" | "dat" | "nas" | "blk" | "bulk") {
        return Format::Nastran;
    }
    if ross::looks_like_ross(text) {
        return Format::Ross;
    }
    Format::Whirl
}

/// A model read from any format, with what the import could not carry over.
#[derive(Debug, Clone, PartialEq)]
pub struct Imported {
    /// The model as a `whirl/1` document.
    pub doc: Document,
    /// What was not carried over exactly (empty for `whirl/1` files).
    pub report: Report,
    /// Reference speeds the source asks for (a Nastran deck's `CAMPBLL` list), rad/s.
    pub speeds: Option<Vec<f64>>,
    /// The source format.
    pub format: Format,
}

/// Imports text in a given format. `file` names it in messages; Nastran `INCLUDE`s are read
/// from disk relative to `dir`.
pub fn import_str(
    text: &str,
    file: &str,
    dir: &Path,
    format: Format,
) -> Result<Imported, ImportError> {
    match format {
        Format::Whirl => {
            let doc = parse_document(text, file).map_err(|e| ImportError {
                file: e.file.clone(),
                line: e.line,
                message: e.message.clone(),
            })?;
            Ok(Imported {
                doc,
                report: Report::default(),
                speeds: None,
                format,
            })
        }
        Format::Nastran => {
            let mut i = nastran::import_deck(text, file, dir, &bulk::disk_reader)?;
            keep_speeds(&mut i);
            Ok(i)
        }
        Format::Ross => ross::import_ross(text, file),
    }
}

/// A deck's Campbell speeds, where they are evenly spaced from below to above, become the
/// model's `[analysis]` speed range and count, so that a saved `whirl/1` file keeps them; the
/// report says which.
fn keep_speeds(i: &mut Imported) {
    let Some(s) = i.speeds.as_ref().filter(|s| s.len() >= 2) else {
        return;
    };
    let (lo, hi, n) = (s[0], s[s.len() - 1], s.len());
    let even = hi > lo
        && s.iter()
            .zip(crate::units::even_speeds(lo, hi, n))
            .all(|(&w, want)| (w - want).abs() <= 1e-9 * hi.abs().max(1.0));
    let rpm = std::f64::consts::PI / 30.0;
    if even
        && n <= crate::model::document::AnalysisSpec::MAX_SPEEDS
        && hi <= crate::model::document::AnalysisSpec::MAX_SPEED
        && lo >= 0.0
    {
        i.doc.analysis.speed_range = Some([lo, hi]);
        i.doc.analysis.speed_count = Some(n);
        i.report.push(
            Severity::Note,
            "",
            None,
            "CAMPBLL".to_owned(),
            format!(
                "the {n} Campbell speeds ({:.6} to {:.6} rpm) are kept as the [analysis] speed_range and speed_count",
                lo / rpm,
                hi / rpm
            ),
        );
    } else {
        i.report.push(
            Severity::Unsupported,
            "",
            None,
            "CAMPBLL".to_owned(),
            format!(
                "the {n} Campbell speeds are not evenly spaced from below to above: the analyses of \
                 this deck use them, but a saved whirl/1 file keeps no speed list"
            ),
        );
    }
}

/// Reads a model file of any format Whirl knows (see [`detect`]).
pub fn import_file(path: &Path) -> Result<Imported, ImportError> {
    let file = path.display().to_string();
    let text = bulk::disk_reader(path)
        .map_err(|e| ImportError::whole(&file, format!("cannot read the file: {e}")))?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    import_str(&text, &file, &dir, detect(path, &text))
}

/// Reads and builds a model file of any format. `whirl/1` errors point at the file's line and
/// column; errors in a model built from another format name the generated field and the file.
pub fn load_any(path: &Path) -> Result<(Imported, FeModel), String> {
    let file = path.display().to_string();
    let text = bulk::disk_reader(path).map_err(|e| format!("{file}: cannot read the file: {e}"))?;
    let format = detect(path, &text);
    if format == Format::Whirl {
        let (doc, model) = load_str(&text, &file).map_err(|e| e.to_string())?;
        let imported = Imported {
            doc,
            report: Report::default(),
            speeds: None,
            format,
        };
        return Ok((imported, model));
    }
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let imported = import_str(&text, &file, &dir, format).map_err(|e| e.to_string())?;
    let model = FeModel::from_document(&imported.doc).map_err(|e| {
        format!(
            "{file}: the model imported from this {} file is not valid: {e}",
            format.as_str()
        )
    })?;
    Ok((imported, model))
}

/// An empty `whirl/1` document with every default, built through serde so that sections added
/// to the format later get their defaults here too.
pub(crate) fn empty_document() -> Document {
    parse_document("format = \"whirl/1\"\n", "(empty)").expect("the empty document parses")
}

/// Formats a real so that it reads back exactly where `width` allows (shortest round trip
/// first), always with a decimal point, within `width` characters.
pub(crate) fn fmt_real(v: f64, width: usize) -> String {
    if v == 0.0 {
        return "0.".into();
    }
    let plain = format!("{v:?}");
    let plain = if plain.contains('.') || plain.contains('e') || plain.contains('E') {
        plain
    } else {
        format!("{plain}.")
    };
    let with_point = |s: String| -> String {
        // `1e5` → `1.e5`: Nastran wants a decimal point in every real.
        if s.contains('.') {
            s
        } else if let Some(p) = s.find(['e', 'E']) {
            format!("{}.{}", &s[..p], &s[p..])
        } else {
            format!("{s}.")
        }
    };
    let plain = with_point(plain.replace("e", "E"));
    if plain.len() <= width {
        return plain;
    }
    for prec in (0..17).rev() {
        let s = with_point(format!("{v:.prec$E}"));
        if s.len() <= width {
            return s;
        }
    }
    with_point(format!("{v:.0E}"))
}
