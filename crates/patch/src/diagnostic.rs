//! Diagnostics shared by every stage that reads a patch: a location, the
//! element concerned, a message and a hint, rendered with the source line the
//! way rustc and naga do.

use std::fmt::{self, Write as _};

/// A line and column in a patch file, both 1-based. Line 0 means "unknown"
/// (patches built in code).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Loc {
    pub line: u32,
    pub col: u32,
}

impl Loc {
    pub const UNKNOWN: Loc = Loc { line: 0, col: 0 };

    pub fn is_known(&self) -> bool {
        self.line > 0
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    Warning,
    Error,
}

impl fmt::Display for Severity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Severity::Warning => "warning",
            Severity::Error => "error",
        })
    }
}

/// One finding about a patch. `code` is a stable short name (e.g.
/// `unknown-kind`) that tests and scripts can match on.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    pub severity: Severity,
    pub code: &'static str,
    pub message: String,
    pub loc: Loc,
    pub element: Option<String>,
    pub hint: Option<String>,
}

impl Diagnostic {
    pub fn error(code: &'static str, message: impl Into<String>, loc: Loc) -> Self {
        Diagnostic {
            severity: Severity::Error,
            code,
            message: message.into(),
            loc,
            element: None,
            hint: None,
        }
    }

    pub fn warning(code: &'static str, message: impl Into<String>, loc: Loc) -> Self {
        Diagnostic {
            severity: Severity::Warning,
            ..Diagnostic::error(code, message, loc)
        }
    }

    pub fn element(mut self, id: impl Into<String>) -> Self {
        self.element = Some(id.into());
        self
    }

    pub fn hint(mut self, hint: impl Into<String>) -> Self {
        self.hint = Some(hint.into());
        self
    }

    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

/// The text of a patch file with its name, kept so diagnostics can quote it.
/// The text is shared: the patch, its netlist and every variant hold the
/// same copy (a generated patch may be tens of megabytes).
#[derive(Debug, Clone)]
pub struct SourceFile {
    pub name: String,
    pub text: std::sync::Arc<str>,
}

impl SourceFile {
    pub fn new(name: impl Into<String>, text: impl Into<std::sync::Arc<str>>) -> Self {
        SourceFile {
            name: name.into(),
            text: text.into(),
        }
    }

    /// Renders a diagnostic as
    ///
    /// ```text
    /// error[pot-setting]: pot setting 1.2 is outside [0, 1]
    ///   --> fig16.yaml:14:14
    ///    |
    /// 14 |     setting: 1.2
    ///    |              ^
    ///    = element: P4
    ///    = hint: ...
    /// ```
    pub fn render(&self, d: &Diagnostic) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "{}[{}]: {}", d.severity, d.code, clean(&d.message));
        let line_text = if d.loc.is_known() {
            self.text.lines().nth(d.loc.line as usize - 1)
        } else {
            None
        };
        let width = d.loc.line.to_string().len().max(1);
        let pad = " ".repeat(width);
        if d.loc.is_known() {
            let _ = writeln!(
                out,
                "{pad}--> {}:{}:{}",
                clean(&self.name),
                d.loc.line,
                d.loc.col
            );
        } else {
            let _ = writeln!(out, "{pad}--> {}", clean(&self.name));
        }
        if let Some(text) = line_text {
            let raw = text.trim_end();
            let text = clean(raw);
            // Columns count characters; tabs keep their width by being copied
            // into the marker line, and an escaped character its escape's.
            let before: String = raw
                .chars()
                .take(d.loc.col.saturating_sub(1) as usize)
                .collect();
            let marker: String = clean(&before)
                .chars()
                .map(|c| if c == '\t' { '\t' } else { ' ' })
                .collect();
            let _ = writeln!(out, "{pad} |");
            let _ = writeln!(out, "{} | {}", d.loc.line, text);
            let _ = writeln!(out, "{pad} | {marker}^");
        }
        if let Some(el) = &d.element {
            let _ = writeln!(out, "{pad} = element: {}", clean(el));
        }
        if let Some(h) = &d.hint {
            let _ = writeln!(out, "{pad} = hint: {}", clean(h));
        }
        out
    }

    pub fn render_all(&self, ds: &[Diagnostic]) -> String {
        ds.iter()
            .map(|d| self.render(d))
            .collect::<Vec<_>>()
            .join("\n")
    }
}

/// Text shown on a terminal: control and bidirectional characters
/// escaped, tabs kept (the caret line copies them).
fn clean(s: &str) -> String {
    s.split('\t')
        .map(|p| anacomp_guard::sanitize(p).into_owned())
        .collect::<Vec<_>>()
        .join("\t")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_source_line_and_caret() {
        let src = SourceFile::new("p.yaml", "a: 1\n  setting: 1.2\n");
        let d = Diagnostic::error("pot-setting", "bad", Loc { line: 2, col: 12 })
            .element("P4")
            .hint("fix it");
        let r = src.render(&d);
        assert!(r.contains("--> p.yaml:2:12"), "{r}");
        assert!(r.contains("2 |   setting: 1.2"), "{r}");
        assert!(r.contains("  |            ^"), "{r}");
        assert!(r.contains("= element: P4"));
        assert!(r.contains("= hint: fix it"));
    }

    #[test]
    fn unknown_location_has_no_source_line() {
        let src = SourceFile::new("p.yaml", "a: 1\n");
        let d = Diagnostic::warning("x", "y", Loc::UNKNOWN);
        let r = src.render(&d);
        assert!(r.starts_with("warning[x]: y"));
        assert!(r.contains("--> p.yaml\n"));
    }
}
