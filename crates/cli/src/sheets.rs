//! The scaling sheets a command reads, and where each came from: a file
//! named on the command line, a file the patch names in its `sheets:` (by a
//! path relative to the patch file), or the ER-1193 sheets built into the
//! binary. So `anacomp scale reverse` or a sweep over `g2` works from any
//! directory, and a default that was read says which one it was.

use std::path::{Path, PathBuf};

use anacomp_patch::{SheetsSpec, Sp};
use anacomp_scaling::{CoefficientSheet, MaxValues, PotSheet};
use clap::Args;

use crate::common::InputError;

/// Which sheet.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Pots,
    MaxValues,
    Coefficients,
    Claims,
}

impl Kind {
    /// The option that names this sheet on the command line.
    pub fn flag(self) -> &'static str {
        match self {
            Kind::Pots => "--pots",
            Kind::MaxValues => "--max",
            Kind::Coefficients => "--coefficients",
            Kind::Claims => "--claims",
        }
    }

    /// The key of the patch's `sheets:` that names this sheet.
    pub fn key(self) -> &'static str {
        match self {
            Kind::Pots => "pots",
            Kind::MaxValues => "max_values",
            Kind::Coefficients => "coefficients",
            Kind::Claims => "claims",
        }
    }

    pub fn what(self) -> &'static str {
        match self {
            Kind::Pots => "pot sheet",
            Kind::MaxValues => "max-value sheet",
            Kind::Coefficients => "coefficient sheet",
            Kind::Claims => "claims sheet",
        }
    }

    /// The built-in sheet: its repository path and its text.
    pub fn builtin(self) -> (&'static str, &'static str) {
        match self {
            Kind::Pots => (
                "scaling/er1193-pots.yaml",
                include_str!("../../../scaling/er1193-pots.yaml"),
            ),
            Kind::MaxValues => (
                "scaling/er1193-max-values.yaml",
                include_str!("../../../scaling/er1193-max-values.yaml"),
            ),
            Kind::Coefficients => (
                "scaling/er1193-coefficients.yaml",
                include_str!("../../../scaling/er1193-coefficients.yaml"),
            ),
            Kind::Claims => (
                "scaling/er1193-claims.yaml",
                include_str!("../../../scaling/er1193-claims.yaml"),
            ),
        }
    }

    fn of(self, s: &SheetsSpec) -> Option<&Sp<String>> {
        match self {
            Kind::Pots => s.pots.as_ref(),
            Kind::MaxValues => s.max_values.as_ref(),
            Kind::Coefficients => s.coefficients.as_ref(),
            Kind::Claims => s.claims.as_ref(),
        }
    }
}

/// Where a sheet came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Origin {
    /// Named on the command line.
    Flag,
    /// Named by the patch's `sheets:`.
    Patch,
    /// The ER-1193 sheet built into the binary.
    Builtin,
}

/// One sheet's text, ready to parse.
#[derive(Clone, Debug)]
pub struct Sheet {
    pub kind: Kind,
    /// How errors and summaries name it: a path, or `scaling/… (built in)`.
    pub name: String,
    /// The file it was read from (None for a built-in sheet).
    pub path: Option<PathBuf>,
    pub text: String,
    pub origin: Origin,
}

fn input(m: String) -> anyhow::Error {
    InputError(format!("error: {m}")).into()
}

/// The patch a sheet may be named by: its file name (paths are relative to
/// its folder) and its `sheets:`.
#[derive(Clone, Copy)]
pub struct PatchSheets<'a> {
    pub file: &'a str,
    pub sheets: Option<&'a SheetsSpec>,
}

impl Sheet {
    /// Resolves one sheet: the command line's file, else the patch's, else the built-in.
    pub fn resolve(
        kind: Kind,
        flag: Option<&Path>,
        patch: Option<PatchSheets>,
    ) -> anyhow::Result<Sheet> {
        let read = |p: &Path, origin: Origin| -> anyhow::Result<Sheet> {
            let text =
                anacomp_guard::read_capped_text(p, anacomp_guard::MAX_SHEET_BYTES, kind.what())
                    .map_err(|e| input(e.to_string()))?;
            Ok(Sheet {
                kind,
                name: p.display().to_string(),
                path: Some(p.to_path_buf()),
                text,
                origin,
            })
        };
        if let Some(p) = flag {
            return read(p, Origin::Flag);
        }
        if let Some(ps) = patch {
            if let Some(rel) = ps.sheets.and_then(|s| kind.of(s)) {
                let r = Path::new(&rel.value);
                if r.is_absolute() {
                    return Err(input(format!(
                        "{}:{}:{}: sheets: {}: `{}` is an absolute path; a patch names its sheets relative to itself, so it can be shared with them",
                        ps.file, rel.loc.line, rel.loc.col, kind.key(), anacomp_guard::sanitize(&rel.value)
                    )));
                }
                let dir = Path::new(ps.file).parent().unwrap_or(Path::new(""));
                let p = dir.join(r);
                return read(&p, Origin::Patch).map_err(|e| {
                    input(format!(
                        "{}:{}:{}: sheets: {}: {}",
                        ps.file,
                        rel.loc.line,
                        rel.loc.col,
                        kind.key(),
                        e.to_string().trim_start_matches("error: ")
                    ))
                });
            }
        }
        let (name, text) = kind.builtin();
        Ok(Sheet {
            kind,
            name: format!("{name} (built in)"),
            path: None,
            text: text.to_string(),
            origin: Origin::Builtin,
        })
    }

    pub fn pots(&self) -> anyhow::Result<PotSheet> {
        PotSheet::from_yaml_str(&self.text, &self.name).map_err(|e| input(e.to_string()))
    }

    pub fn max_values(&self) -> anyhow::Result<MaxValues> {
        MaxValues::from_yaml_str(&self.text, &self.name).map_err(|e| input(e.to_string()))
    }

    pub fn coefficients(&self) -> anyhow::Result<CoefficientSheet> {
        CoefficientSheet::from_yaml_str(&self.text, &self.name).map_err(|e| input(e.to_string()))
    }
}

/// Says on one stderr line which sheets were defaults (not named on the
/// command line) and where they came from.
pub fn announce(sheets: &[&Sheet]) {
    if let Some(line) = announcement(sheets) {
        eprintln!("{line}");
    }
}

/// The line [`announce`] prints, if any sheet was a default.
pub fn announcement(sheets: &[&Sheet]) -> Option<String> {
    let defaults: Vec<&&Sheet> = sheets.iter().filter(|s| s.origin != Origin::Flag).collect();
    if defaults.is_empty() {
        return None;
    }
    let parts: Vec<String> = defaults
        .iter()
        .map(|s| match s.origin {
            Origin::Builtin => format!("{} {}", s.kind.what(), s.name),
            Origin::Patch => format!(
                "{} {} (the patch's sheets: {})",
                s.kind.what(),
                s.name,
                s.kind.key()
            ),
            Origin::Flag => unreachable!("filtered out"),
        })
        .collect();
    let flags: Vec<&str> = defaults.iter().map(|s| s.kind.flag()).collect();
    Some(format!(
        "note: using the {}; {} name{} other{}",
        parts.join(", "),
        flags.join(", "),
        if flags.len() == 1 { "s" } else { "" },
        if flags.len() == 1 { "" } else { "s" },
    ))
}

/// `--pots` and `--max`: the pot sheet and the max-value table.
#[derive(Args, Clone, Debug, Default)]
pub struct Sheets {
    /// The pot sheet (default: the patch's `sheets: pots:`, else the built-in ER-1193 sheet).
    #[arg(long, value_name = "FILE")]
    pub pots: Option<PathBuf>,
    /// The max-value table (default: the patch's `sheets: max_values:`, else the built-in ER-1193 table).
    #[arg(long, value_name = "FILE")]
    pub max: Option<PathBuf>,
}

/// The three sheets of the forward scaling pass, resolved.
pub struct Forward {
    pub pots: Sheet,
    pub max: Sheet,
    pub coefficients: Option<Sheet>,
}

impl Forward {
    pub fn resolve(
        s: &Sheets,
        coefficients: Option<Option<&Path>>,
        patch: Option<PatchSheets>,
    ) -> anyhow::Result<Forward> {
        Ok(Forward {
            pots: Sheet::resolve(Kind::Pots, s.pots.as_deref(), patch)?,
            max: Sheet::resolve(Kind::MaxValues, s.max.as_deref(), patch)?,
            coefficients: match coefficients {
                Some(c) => Some(Sheet::resolve(Kind::Coefficients, c, patch)?),
                None => None,
            },
        })
    }

    pub fn all(&self) -> Vec<&Sheet> {
        let mut v = vec![&self.pots, &self.max];
        v.extend(self.coefficients.as_ref());
        v
    }

    /// The files read (outputs must not overwrite them).
    pub fn files(&self) -> Vec<PathBuf> {
        self.all().iter().filter_map(|s| s.path.clone()).collect()
    }

    pub fn announce(&self) {
        announce(&self.all());
    }
}

/// The `sheets:` of a loaded patch (parsed again from its text).
pub fn of_patch(file: &anacomp_patch::SourceFile) -> Option<SheetsSpec> {
    anacomp_patch::load_str(&file.name, &file.text)
        .ok()?
        .file
        .sheets
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_sheets_parse() {
        let f = Forward::resolve(&Sheets::default(), Some(None), None).unwrap();
        assert_eq!(f.pots.origin, Origin::Builtin);
        f.pots.pots().unwrap();
        f.max.max_values().unwrap();
        f.coefficients.as_ref().unwrap().coefficients().unwrap();
        let line = announcement(&f.all()).unwrap();
        assert!(
            line.contains("scaling/er1193-pots.yaml (built in)"),
            "{line}"
        );
        assert!(
            line.contains("--pots, --max, --coefficients name others"),
            "{line}"
        );
    }

    #[test]
    fn a_flag_is_not_announced() {
        let s = Sheet {
            kind: Kind::Pots,
            name: "x".into(),
            path: None,
            text: String::new(),
            origin: Origin::Flag,
        };
        assert_eq!(announcement(&[&s]), None);
    }
}
