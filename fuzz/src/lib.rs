//! Shared pieces of the fuzz targets: the report's shipped scaling sheets,
//! loaded once, and the two scaling passes every sheet target drives. A
//! target swaps one sheet for the fuzzed one and keeps the other two.

use std::sync::OnceLock;

use anacomp_scaling::{
    forward, reverse, CoefficientSheet, Coefficients, GainRule, MaxValues, PotSheet,
};

/// The report's three sheets as the binary ships them.
pub struct Shipped {
    pub pots: PotSheet,
    pub max: MaxValues,
    pub coefficients: Coefficients,
}

/// The shipped sheets, parsed on first use.
pub fn shipped() -> &'static Shipped {
    static SHIPPED: OnceLock<Shipped> = OnceLock::new();
    SHIPPED.get_or_init(|| Shipped {
        pots: PotSheet::from_yaml_str(include_str!("../../scaling/er1193-pots.yaml"), "pots.yaml")
            .expect("the shipped pot sheet loads"),
        max: MaxValues::from_yaml_str(
            include_str!("../../scaling/er1193-max-values.yaml"),
            "max.yaml",
        )
        .expect("the shipped max-value sheet loads"),
        coefficients: CoefficientSheet::from_yaml_str(
            include_str!("../../scaling/er1193-coefficients.yaml"),
            "coefficients.yaml",
        )
        .expect("the shipped coefficient sheet loads")
        .coefficients(),
    })
}

/// Both passes on one set of sheets: each must give a result or an error.
pub fn both_passes(pots: &PotSheet, max: &MaxValues, coefficients: &Coefficients) {
    let _ = reverse(pots, max);
    let _ = forward(pots, coefficients, max, &GainRule::er1193());
}
