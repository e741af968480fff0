//! The validated netlist: the second stage of anacomp's pipeline.
//!
//! [`validate`] turns an unchecked [`anacomp_patch::Patch`] into a
//! [`Netlist`]: every element resolved to a typed [`ElementId`], every input
//! gain checked against the machine, the run and recorder settings filled in
//! with their defaults, and every algebraic loop found and named. Everything
//! downstream (scaling, adjoint, compiler) works on a `Netlist` and can rely on
//! it being well formed.

mod cone;
mod kind;
mod lint;
mod loops;
mod model;
mod settings;
mod validate;

pub use kind::{ElementKind, Field, Linearity, UnknownKind};
pub use model::*;
pub use validate::{validate, ValidateOptions, ValidationError};
