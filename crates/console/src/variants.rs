//! Named variants of a patch, as the console sees them: which there are,
//! the patch as one of them makes it, and the current pots saved as a new
//! one. The list and the overlays are the patch's own `variants:` section
//! (anacomp-patch's named overlays), applied as the CLI's `--variant` does;
//! a saved variant is a copy of the patch whose pots hold the settings,
//! under a comment header that names the variant and lists the changes.

use anacomp_patch::Patch;
use serde::Serialize;

use crate::save;

/// One named variant of a patch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariantInfo {
    pub name: String,
    pub description: String,
}

/// A pot setting to save: the pot's id, its setting in the file as loaded,
/// and the new one.
#[derive(Debug, Clone, PartialEq)]
pub struct PotChange {
    pub pot: String,
    pub old: f64,
    pub new: f64,
}

/// The variants `patch` declares.
pub fn list(patch: &Patch) -> Vec<VariantInfo> {
    patch
        .variant_summaries()
        .into_iter()
        .map(|s| VariantInfo {
            name: s.name,
            description: s.description,
        })
        .collect()
}

/// The patch as variant `name` makes it; `None` is the patch as written.
pub fn apply(patch: &Patch, name: Option<&str>) -> Result<Patch, String> {
    match name {
        None => Ok(patch.clone()),
        Some(n) => patch.variant(n).map_err(|e| e.to_string()),
    }
}

/// `patch`'s text with `pots` saved as variant `name` (the pots not named
/// keep their settings). `from` names the file for the record.
pub fn save(
    patch: &Patch,
    name: &str,
    description: &str,
    from: &str,
    pots: &[PotChange],
) -> Result<String, String> {
    let settings: Vec<(String, f64)> = pots.iter().map(|c| (c.pot.clone(), c.new)).collect();
    let body = save::with_settings(&patch.source.text, &patch.file, &settings)
        .map_err(|e| e.to_string())?;
    let changes: Vec<(String, f64, f64)> = pots
        .iter()
        .filter(|c| c.old.to_bits() != c.new.to_bits())
        .map(|c| (c.pot.clone(), c.old, c.new))
        .collect();
    Ok(format!(
        "{}{body}",
        save::header(name, description, from, &changes)
    ))
}
