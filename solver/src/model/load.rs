//! Reading model files: TOML text → [`Document`] → [`FeModel`], with errors that say
//! `file:line:column: what is wrong`.

use std::fmt;
use std::path::Path;

use toml::de::{DeTable, DeValue};

use super::build::FeModel;
use super::document::Document;
use super::path::{ModelError, Seg};

/// A model file that could not be read, parsed or validated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct LoadError {
    /// The file name as given.
    pub file: String,
    /// 1-based line, when the problem has a place in the file.
    pub line: Option<usize>,
    /// 1-based column (characters), with `line`.
    pub column: Option<usize>,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.line, self.column) {
            (Some(l), Some(c)) => write!(f, "{}:{l}:{c}: {}", self.file, self.message),
            _ => write!(f, "{}: {}", self.file, self.message),
        }
    }
}

impl LoadError {
    fn at(file: &str, text: &str, offset: Option<usize>, message: String) -> Self {
        let (line, column) = match offset {
            Some(o) => {
                let (l, c) = line_col(text, o);
                (Some(l), Some(c))
            }
            None => (None, None),
        };
        Self {
            file: file.to_owned(),
            line,
            column,
            message,
        }
    }
}

/// 1-based line and column (in characters) of a byte offset.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..floor_char_boundary(text, offset)];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[line_start..].chars().count() + 1)
}

fn floor_char_boundary(s: &str, mut i: usize) -> usize {
    while i > 0 && !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// For each line of `text`, whether it starts inside a multi-line string (`"""` or `'''`).
/// Comments and one-line strings are skipped, so that a quote inside them opens nothing.
fn string_lines(text: &str) -> Vec<bool> {
    // The end of a string closed by `close` in `rest` (after the delimiter), if on this line: a
    // basic string's delimiter preceded by an odd run of backslashes is escaped.
    fn end(rest: &str, close: &str) -> Option<usize> {
        let basic = close.starts_with('"');
        let mut from = 0;
        while let Some(i) = rest[from..].find(close).map(|i| i + from) {
            let escapes = rest[..i].bytes().rev().take_while(|&b| b == b'\\').count();
            if !basic || escapes % 2 == 0 {
                return Some(i + close.len());
            }
            from = i + 1;
        }
        None
    }
    let mut out = Vec::new();
    let mut open: Option<&str> = None;
    for line in text.split_inclusive('\n') {
        out.push(open.is_some());
        let mut rest = line;
        loop {
            if let Some(close) = open {
                match end(rest, close) {
                    Some(i) => {
                        rest = &rest[i..];
                        open = None;
                    }
                    None => break,
                }
            } else {
                let Some(i) = rest.find(['#', '"', '\'']) else {
                    break;
                };
                let r = &rest[i..];
                if r.starts_with('#') {
                    break;
                }
                let delim = if r.starts_with("\"\"\"") || r.starts_with("'''") {
                    &r[..3]
                } else {
                    &r[..1]
                };
                let after = &r[delim.len()..];
                if delim.len() == 3 {
                    open = Some(delim);
                    rest = after;
                } else {
                    match end(after.trim_end_matches(['\n', '\r']), delim) {
                        Some(j) => rest = &after[j..],
                        None => break,
                    }
                }
            }
        }
    }
    out
}

/// Parses a model document. `file` is only used in messages.
pub fn parse_document(text: &str, file: &str) -> Result<Document, LoadError> {
    toml::from_str::<Document>(text).map_err(|e| {
        let offset = e.span().map(|s| s.start);
        let mut msg = plain_types(e.message().trim());
        // TOML's bare "duplicate key": which key, and where it was set first.
        if msg == "duplicate key"
            && let Some(why) = offset.and_then(|o| duplicate(text, o))
        {
            msg = why;
        }
        // The error names the field it is in, as the model checks do (`analysis.modes: …`);
        // an unknown key names its table (the message names the key); a syntax error, which
        // leaves no document to look in, names nothing.
        // The document's own missing field (`format`) is no table's.
        let path = offset
            .filter(|_| !msg.starts_with("missing field `format`"))
            .and_then(|o| path_at(text, o));
        // A list written as one table or one table as a list: which header to write, in place
        // of serde's type complaint (`invalid type: table, expected an array`), which names
        // neither.
        let hint = match offset.and_then(|o| header_at(text, o)) {
            Some(("materials", true)) => Some((
                "materials",
                "`[[materials]]` starts a list, but `materials` is one table of named \
                 materials: write `[materials.NAME]`"
                    .to_string(),
            )),
            Some((name, true)) if SINGLE_TABLES.contains(&name) => Some((
                name,
                format!(
                    "`[[{name}]]` starts an entry of a list, but `{name}` is one table: write \
                     `[{name}]`"
                ),
            )),
            Some((name, false)) if LISTS.contains(&name) && msg.contains("invalid type: table") => {
                Some((
                    name,
                    format!(
                        "`[{name}]` is one table, but `{name}` is a list of tables: write \
                         `[[{name}]]` for every entry"
                    ),
                ))
            }
            _ => None,
        };
        let msg = match (hint, path) {
            (Some((name, hint)), _) if msg.starts_with("invalid type") => {
                format!("{name}: {hint}")
            }
            (hint, path) => {
                let msg = match path {
                    Some(path) => format!("{path}: {msg}"),
                    None => msg,
                };
                match hint {
                    Some((_, hint)) => format!("{msg} ({hint})"),
                    None => msg,
                }
            }
        };
        LoadError::at(file, text, offset, msg)
    })
}

/// The top-level keys of the format that are one table each, and those that are lists of
/// tables.
const SINGLE_TABLES: [&str; 3] = ["analysis", "stator", "materials"];
const LISTS: [&str; 7] = [
    "nodes",
    "rotors",
    "bearings",
    "unbalances",
    "rubs",
    "squeeze_films",
    "cracks",
];

/// The name in a `[[name]]` (true) or `[name]` (false) header when the line holding `offset`
/// is one.
fn header_at(text: &str, offset: usize) -> Option<(&str, bool)> {
    let offset = floor_char_boundary(text, offset.min(text.len()));
    let start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    header(text[start..].lines().next()?)
}

/// The name in a `[[name]]` (true) or `[name]` (false) header line.
fn header(line: &str) -> Option<(&str, bool)> {
    let line = line.trim_start_matches('\u{feff}').trim();
    let (inner, list) = match line.strip_prefix("[[") {
        Some(rest) => (rest.split("]]").next()?, true),
        None => (line.strip_prefix('[')?.split(']').next()?, false),
    };
    let inner = inner.trim();
    (!inner.is_empty() && key_path(inner)).then_some((inner, list))
}

/// Whether `s` reads as a header's dotted key (a line of a multi-line array that starts with
/// `[` does not).
fn key_path(s: &str) -> bool {
    s.chars()
        .all(|c| c.is_alphanumeric() || "_-. \"'".contains(c))
}

/// TOML's bare "duplicate key" with the key named and where it was set first: a `[bearings]`
/// header below `[[bearings]]` entries, a table header written twice, a key set twice.
fn duplicate(text: &str, offset: usize) -> Option<String> {
    let offset = floor_char_boundary(text, offset.min(text.len()));
    let rest = &text[offset..];
    let key = match rest.chars().next()? {
        q @ ('"' | '\'') => {
            // A basic string's `\"` does not end it.
            let mut escaped = false;
            let end = rest[1..].char_indices().find_map(|(i, c)| {
                let close = c == q && !escaped;
                escaped = q == '"' && c == '\\' && !escaped;
                close.then_some(i + 2)
            })?;
            &rest[..end]
        }
        _ => {
            let end = rest
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '-'))
                .unwrap_or(rest.len());
            &rest[..end]
        }
    };
    if key.is_empty() {
        return None;
    }
    let start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line_of = |at: usize| text[..at].matches('\n').count() + 1;
    // The lines above this one, nearest first, with their offsets; none that starts inside a
    // multi-line string (its text is neither a key nor a header).
    let above = || {
        text[..start]
            .split_inclusive('\n')
            .zip(string_lines(&text[..start]))
            .scan(0, |at, (l, quoted)| {
                let here = *at;
                *at += l.len();
                Some((here, l.trim_start_matches('\u{feff}').trim(), quoted))
            })
            .filter(|l| !l.2)
            .map(|(at, l, _)| (at, l))
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
    };
    if let Some((name, list)) = header_at(text, offset) {
        for (at, l) in above() {
            match header(l) {
                // The entry of a list of tables that this table belongs to: the first one is
                // not in it.
                Some((n, true)) if name.starts_with(&format!("{n}.")) => break,
                Some((n, true)) if n == name && !list => {
                    return Some(format!(
                        "duplicate key `{key}`: `[{name}]` names the list of the `[[{name}]]` \
                         entries above (the last on line {}); write `[[{name}]]` to add an entry",
                        line_of(at)
                    ));
                }
                Some((n, false)) if n == name => {
                    return Some(format!(
                        "duplicate key `{key}`: the table `[{name}]` is already on line {}{}",
                        line_of(at),
                        if !list {
                            "; write its keys under one header".to_string()
                        } else if LISTS.contains(&name) {
                            format!(
                                "; `{name}` is a list of tables: write `[[{name}]]` for every \
                                 entry"
                            )
                        } else {
                            String::new()
                        }
                    ));
                }
                _ => {}
            }
        }
        return Some(format!(
            "duplicate key `{key}`: `{name}` is already defined above"
        ));
    }
    // A key set twice: above it in the same table, or within this line (an inline table).
    let line = text[start..].lines().next().unwrap_or("");
    let first = offset == start + line.len() - line.trim_start().len();
    let sets = |l: &str| {
        l.strip_prefix(key)
            .is_some_and(|r| r.trim_start().starts_with(['=', '.']))
    };
    if first {
        for (at, l) in above() {
            if header(l).is_some() {
                break;
            }
            if sets(l) {
                return Some(format!(
                    "duplicate key `{key}`: it is already set in this table, on line {}",
                    line_of(at)
                ));
            }
        }
    }
    Some(format!(
        "duplicate key `{key}`: it is already set in this table"
    ))
}

/// The serde and Rust words in a type error in the words of the format guide:
/// `expected usize` → `expected a whole number (0 or more)`, `sequence` → `an array`.
fn plain_types(msg: &str) -> String {
    const WORDS: [(&str, &str); 13] = [
        ("expected usize", "expected a whole number (0 or more)"),
        ("expected u64", "expected a whole number (0 or more)"),
        ("expected u32", "expected a whole number (0 or more)"),
        ("expected u16", "expected a whole number (0 or more)"),
        ("expected u8", "expected a whole number (0 or more)"),
        ("expected i64", "expected a whole number"),
        ("expected i32", "expected a whole number"),
        ("expected f64", "expected a number"),
        ("expected f32", "expected a number"),
        ("expected a sequence", "expected an array"),
        ("invalid type: sequence", "invalid type: array"),
        ("invalid type: map", "invalid type: table"),
        ("expected a map", "expected a table"),
    ];
    // `expected struct DiskBody`: a table of that kind.
    let mut out = match msg.find("expected struct ") {
        Some(i) => {
            let rest = &msg[i + "expected struct ".len()..];
            let end = rest
                .find(|c: char| !c.is_alphanumeric() && c != '_')
                .unwrap_or(rest.len());
            format!("{}expected a table{}", &msg[..i], &rest[end..])
        }
        None => msg.to_owned(),
    };
    for (from, to) in WORDS {
        // Whole words only: `expected u8` must not touch `expected u80…`.
        let mut at = 0;
        while let Some(i) = out[at..].find(from).map(|i| i + at) {
            let end = i + from.len();
            let whole = out[end..]
                .chars()
                .next()
                .is_none_or(|c| !c.is_alphanumeric() && c != '_');
            if whole {
                out.replace_range(i..end, to);
                at = i + to.len();
            } else {
                at = end;
            }
        }
    }
    out
}

/// The field path (`analysis.speed_count`, `rotors[0].stations[3].od`) of the narrowest key or
/// value of the file whose span holds the byte `offset`, or None where the file does not parse
/// as TOML or the offset lies in no field. An offset on a key gives the path of the key's
/// table: serde reports an unknown field at its key, and its message names the key already.
fn path_at(text: &str, offset: usize) -> Option<String> {
    let doc = DeTable::parse(text).ok()?;
    let mut best: Option<(usize, String)> = None;
    walk_table(doc.get_ref(), "", offset, &mut best);
    best.map(|(_, p)| p).filter(|p| !p.is_empty())
}

type Best = Option<(usize, String)>;

/// Takes `path` as the best so far when `span` holds `offset` and is no wider than the best
/// (the deeper of two equal spans, visited later, wins).
fn consider(span: std::ops::Range<usize>, path: &str, offset: usize, best: &mut Best) {
    let holds = span.contains(&offset) || (span.is_empty() && span.start == offset);
    if holds && best.as_ref().is_none_or(|(w, _)| span.len() <= *w) {
        *best = Some((span.len(), path.to_owned()));
    }
}

fn walk_table(t: &DeTable, prefix: &str, offset: usize, best: &mut Best) {
    for (k, v) in t {
        // A key that is no bare key (`"my.steel"`) is written quoted, as in the file.
        let name = k.get_ref();
        let bare = !name.is_empty()
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        let name = if bare {
            name.to_string()
        } else {
            format!("{name:?}")
        };
        let path = if prefix.is_empty() {
            name
        } else {
            format!("{prefix}.{name}")
        };
        walk_value(v, &path, offset, best);
        // The key itself (after its value, so that it wins a tie with the implicit table of a
        // dotted key): the error is about this entry of the table (unknown, or a header whose
        // body is of the wrong kind), so the path stops at the table.
        consider(k.span(), prefix, offset, best);
    }
}

fn walk_value(v: &toml::Spanned<DeValue>, path: &str, offset: usize, best: &mut Best) {
    consider(v.span(), path, offset, best);
    match v.get_ref() {
        DeValue::Table(t) => walk_table(t, path, offset, best),
        DeValue::Array(a) => {
            for (i, e) in a.iter().enumerate() {
                walk_value(e, &format!("{path}[{i}]"), offset, best);
            }
        }
        _ => {}
    }
}

/// Parses and builds a model from text.
pub fn load_str(text: &str, file: &str) -> Result<(Document, FeModel), LoadError> {
    let doc = parse_document(text, file)?;
    let model = FeModel::from_document(&doc).map_err(|e| locate(text, file, &e))?;
    Ok((doc, model))
}

/// Reads, parses and builds a model file.
pub fn load_file(path: &Path) -> Result<(Document, FeModel), LoadError> {
    let file = path.display().to_string();
    // Regular files only, and at most the import limit (a device or pipe has no end).
    let text = crate::interop::bulk::disk_reader(path).map_err(|e| LoadError {
        file: file.clone(),
        line: None,
        column: None,
        message: format!("cannot read the file: {e}"),
    })?;
    load_str(&text, &file)
}

/// Turns a model error into a file error at the span of the field it names (or, when that
/// field is absent from the file, of the nearest enclosing table).
pub fn locate(text: &str, file: &str, e: &ModelError) -> LoadError {
    let offset = DeTable::parse(text).ok().map(|t| {
        let mut span = t.span();
        let mut cur: Option<&DeValue> = None;
        let mut table: Option<&DeTable> = Some(t.get_ref());
        for seg in &e.path.0 {
            let next = match (seg, table, cur) {
                (Seg::Key(k), Some(tab), _) => tab.get(k.as_str()),
                (Seg::Index(i), _, Some(DeValue::Array(a))) => a.get(*i),
                _ => None,
            };
            match next {
                Some(v) => {
                    span = v.span();
                    cur = Some(v.get_ref());
                    table = match v.get_ref() {
                        DeValue::Table(t) => Some(t),
                        _ => None,
                    };
                }
                None => break,
            }
        }
        span.start
    });
    LoadError::at(file, text, offset, e.to_string())
}
