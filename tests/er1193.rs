//! The report's machine (ER-1193 Figures 1 and 16, the Press weighting
//! filter): end-to-end checks against analytic solutions and the physical
//! model. (Being written.)
