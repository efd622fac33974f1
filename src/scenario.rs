//! Compatibility re-exports for tools and tests written against the former `scenario` module:
//! the request types ([`crate::input::request`]), validation and resolution ([`crate::input::resolve`]) and the
//! solver's model ([`crate::fem::model`]). Nothing inside the crate imports this module (it
//! would close an import cycle); code in the crate names the module that owns each item.

pub use crate::fem::model::element::added_mass_coefficient_for;
pub use crate::fem::model::*;
pub use crate::fem::water::current::{
    DEFAULT_DRAG_COEFFICIENT, WATER_KINEMATIC_VISCOSITY_M2_S, ittc57_friction,
};
pub use crate::input::request::*;
pub use crate::input::resolve::*;
