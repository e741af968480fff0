//! The parameters a study turns (`sweep`'s axes, `optimize`'s variables):
//! a pot by its id, set directly, or a physical coefficient of the sheet
//! (g2, a0, a1, …), set through the forward scaling pass, which re-sets
//! only the pots whose coefficient uses it.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use anacomp_netlist::{validate, Netlist, Part, ValidateOptions};
use anacomp_patch::{PatchFile, Sp};
use anacomp_scaling::{
    apply_settings, apply_settings_to_netlist, forward as forward_pass, Coefficients, GainRule,
    MaxValues, PotSheet,
};

use crate::common::{self, InputError};
use crate::sheets::{self, PatchSheets, Sheets};

/// How one parameter reaches the patch.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Knob {
    Coefficient,
    Pot(usize),
}

/// The sheets a coefficient goes through, and the pots they re-set.
pub(crate) struct Forward {
    pub(crate) sheet: PotSheet,
    pub(crate) max: MaxValues,
    pub(crate) coeffs: Coefficients,
    pub(crate) uses: BTreeSet<u32>,
}

/// Resolved parameters of a patch, ready to set.
pub struct Knobs {
    names: Vec<String>,
    knobs: Vec<Knob>,
    forward: Option<Forward>,
    base: PatchFile,
    /// The files read besides the patch (outputs must not overwrite them).
    pub inputs: Vec<PathBuf>,
}

fn bad(m: String) -> anyhow::Error {
    anyhow::Error::from(InputError(format!("error: {m}")))
}

impl Knobs {
    /// Resolves `names` on the loaded patch; `flag` names the option in messages.
    pub fn new(
        l: &common::Loaded,
        names: &[String],
        sheets: &Sheets,
        coefficients: Option<&Path>,
        flag: &str,
        variant: Option<&str>,
    ) -> anyhow::Result<Knobs> {
        let net = &l.net;
        // The text already loaded (and hashed into a run's identity), not a
        // second read; with the same variant as `l`'s netlist.
        let text =
            anacomp_patch::load_str(&l.file.name, &l.file.text).map_err(|e| bad(e.to_string()))?;
        let base = match variant {
            Some(v) => text.variant(v).map_err(|e| bad(e.to_string()))?,
            None => text,
        }
        .file;
        let mut needs_sheets = false;
        let knobs: Vec<Knob> = names
            .iter()
            .map(|name| match net.find(name) {
                Some(id) if matches!(net.element(id).part, Part::Pot { .. }) => {
                    Ok(Knob::Pot(id.index()))
                }
                Some(_) => Err(bad(format!(
                    "{flag} {name}: `{name}` is not a pot; name a pot id or a coefficient of the sheet"
                ))),
                None => {
                    needs_sheets = true;
                    Ok(Knob::Coefficient)
                }
            })
            .collect::<Result<_, _>>()?;
        let mut inputs = Vec::new();
        let forward = if needs_sheets {
            let f = sheets::Forward::resolve(
                sheets,
                Some(coefficients),
                Some(PatchSheets {
                    file: &l.file.name,
                    sheets: base.sheets.as_ref(),
                }),
            )?;
            f.announce();
            let coef_sheet = f.coefficients.as_ref().expect("asked for");
            let sheet = f.pots.pots()?;
            let max = common::max_values_of_patch(net, &f.max.max_values()?);
            let coeffs = coef_sheet.coefficients()?.coefficients();
            for (name, k) in names.iter().zip(&knobs) {
                if matches!(k, Knob::Coefficient) && coeffs.get(name).is_none() {
                    return Err(bad(format!(
                        "{flag} {name}: neither a pot of the patch nor a coefficient of {}; coefficients: {}",
                        coef_sheet.name,
                        coeffs.iter().map(|(k, _)| k).collect::<Vec<_>>().join(", ")
                    )));
                }
            }
            // Only the pots whose coefficient uses a turned name are re-set; the
            // rest keep the patch's dials (an operator's corrections, a rewired
            // pot such as X_A < 0) rather than the sheet's.
            let varied: Vec<&str> = names
                .iter()
                .zip(&knobs)
                .filter(|(_, k)| matches!(k, Knob::Coefficient))
                .map(|(n, _)| n.as_str())
                .collect();
            let uses: BTreeSet<u32> = sheet
                .defined()
                .filter(|(_, e)| e.coefficient.symbols().any(|s| varied.contains(&s)))
                .map(|(p, _)| p.number)
                .collect();
            inputs.extend(f.files());
            Some(Forward {
                sheet,
                max,
                coeffs,
                uses,
            })
        } else {
            None
        };
        Ok(Knobs {
            names: names.to_vec(),
            knobs,
            forward,
            base,
            inputs,
        })
    }

    /// Each parameter's value in the patch as loaded: a pot's setting, a
    /// coefficient's value on the sheet.
    pub fn current(&self, net: &Netlist) -> Vec<f64> {
        self.knobs
            .iter()
            .zip(&self.names)
            .map(|(k, name)| match k {
                Knob::Pot(i) => {
                    let Part::Pot { setting, .. } = net.elements[*i].part else {
                        unreachable!("resolved as a pot")
                    };
                    setting
                }
                Knob::Coefficient => self
                    .forward
                    .as_ref()
                    .and_then(|f| f.coeffs.get(name))
                    .expect("resolved as a coefficient"),
            })
            .collect()
    }

    /// True when `name` is a pot (its values must lie in [0, 1]).
    pub fn is_pot(&self, index: usize) -> bool {
        matches!(self.knobs[index], Knob::Pot(_))
    }

    /// The patch with every parameter set to `vals` (in the order of the
    /// names).
    pub fn netlist_at(&self, net: &Netlist, vals: &[f64]) -> anyhow::Result<Netlist> {
        let mut point = net.clone();
        let names = self.names.iter().map(String::as_str);
        match write_settings(
            &mut point,
            net,
            &self.base,
            self.forward.as_ref(),
            names
                .zip(self.knobs.iter().copied())
                .zip(vals.iter().copied()),
        )? {
            Some(f) => reload(&f),
            None => Ok(point),
        }
    }
}

/// Writes one setting of the parameters (name, how it reaches the patch,
/// value) into `point`, a copy of `net` in which every earlier setting
/// wrote the same pots: the coefficients through the forward scaling pass,
/// the pots directly. Where the patch file's validation must judge a
/// setting, the edited file of `base` is returned instead, for the caller
/// to validate again (`point` is then part-way).
pub(crate) fn write_settings<'a>(
    point: &mut Netlist,
    net: &Netlist,
    base: &PatchFile,
    forward: Option<&Forward>,
    params: impl Iterator<Item = ((&'a str, Knob), f64)> + Clone,
) -> anyhow::Result<Option<PatchFile>> {
    let mut file: Option<PatchFile> = None;
    if let Some(f) = forward {
        let mut c = f.coeffs.clone();
        let mut any = false;
        for ((name, k), v) in params.clone() {
            if matches!(k, Knob::Coefficient) {
                c.insert(name.to_string(), v);
                any = true;
            }
        }
        if any {
            let mut res = forward_pass(&f.sheet, &c, &f.max, &GainRule::er1193())?;
            res.settings.retain(|p| f.uses.contains(&p.number));
            res.unsettable.retain(|p| f.uses.contains(&p.number));
            if let Some(u) = res.unsettable.first() {
                let vals: Vec<f64> = params.clone().map(|(_, v)| v).collect();
                anyhow::bail!(
                    "at {vals:?} pot {} cannot be set (needs gain {:.1})",
                    u.number,
                    u.needed_gain
                );
            }
            if apply_settings_to_netlist(point, &res).is_none() {
                file = Some(apply_settings(base, net, &res)?.0);
            }
        }
    }
    for ((_, k), v) in params {
        if let Knob::Pot(i) = k {
            if !(0.0..=1.0).contains(&v) {
                anyhow::bail!("pot setting {v} is outside [0, 1]");
            }
            if let Part::Pot { setting, .. } = &mut point.elements[i].part {
                *setting = v;
            }
            if let Some(f) = &mut file {
                f.elements.value[i].value.setting = Some(Sp::new(v));
            }
        }
    }
    Ok(file)
}

fn reload(file: &PatchFile) -> anyhow::Result<Netlist> {
    let text = anacomp_patch::to_yaml(file).map_err(|e| anyhow::anyhow!(e))?;
    let p = anacomp_patch::load_str("study.yaml", &text)?;
    Ok(validate(&p, ValidateOptions::default())
        .map_err(|e| anyhow::anyhow!("{e}"))?
        .0)
}
